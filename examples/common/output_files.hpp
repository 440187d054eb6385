#pragma once
// Output files every example writes: a text file, a CSV cut back to a resumed run's checkpoint,
// and a gnuplot figure drawn from its script.

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>

#include "nasrl/core/atomic_file.hpp"

namespace nasrl_examples {

// Replaces the file whole (a run killed while writing keeps the previous version).
inline void write_text(const std::filesystem::path& path, const std::string& text) {
  nasrl::core::write_file_atomically(path, text, "write_text");
}

// The rows of a CSV (without its header) whose first column, an iteration or env-step count, is at
// most `last`: what a run resumed from a checkpoint keeps of the rows it wrote before. A last line
// without its newline is a row torn by a kill while appending, and is dropped.
inline std::string csv_rows_up_to(const std::filesystem::path& path, long last) {
  std::ifstream in(path);
  std::string line;
  std::string rows;
  for (bool header = true; std::getline(in, line); header = false)
    if (!header && !in.eof() && !line.empty() && std::stol(line.substr(0, line.find(','))) <= last)
      rows += line + "\n";
  return rows;
}

// Cuts a CSV back to its header and csv_rows_up_to(path, last); a missing file stays missing.
inline void keep_rows_up_to(const std::filesystem::path& path, long last) {
  std::ifstream in(path);
  std::string header;
  if (!std::getline(in, header)) return;
  in.close();
  write_text(path, header + "\n" + csv_rows_up_to(path, last));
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
