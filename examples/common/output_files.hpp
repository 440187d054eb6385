#pragma once
// Output files every example writes: a text file, a CSV cut back to a resumed run's checkpoint,
// and a gnuplot figure drawn from its script.

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>

#include "nasrl/core/error.hpp"

namespace nasrl_examples {

inline void write_text(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path);
  nasrl::core::require(static_cast<bool>(out), "cannot write '", path.string(), "'");
  out << text;
}

// Keeps the header and the rows of a CSV whose first column (iteration or env steps) is at most
// `last`: a run resumed from a checkpoint drops the rows written after it and writes them again.
inline void keep_rows_up_to(const std::filesystem::path& path, long last) {
  std::ifstream in(path);
  if (!in) return;
  std::string line;
  std::string kept;
  bool header = true;
  while (std::getline(in, line)) {
    if (header || (!line.empty() && std::stol(line.substr(0, line.find(','))) <= last))
      kept += line + "\n";
    header = false;
  }
  in.close();
  write_text(path, kept);
}

// Draws a gnuplot script if gnuplot is installed; a missing or failing gnuplot is a note, not
// an error (the CSVs are the results).
inline void run_gnuplot(const std::filesystem::path& script) {
  if (std::system("command -v gnuplot > /dev/null 2>&1") != 0) {
    std::cerr << "note: gnuplot not found, " << script << " not drawn\n";
    return;
  }
  const std::string command = "gnuplot '" + script.string() + "'";
  if (std::system(command.c_str()) != 0) std::cerr << "note: gnuplot failed on " << script << "\n";
}

}  // namespace nasrl_examples
