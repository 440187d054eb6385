#pragma once
// Output files every example writes: a text file and a gnuplot figure drawn from its script.

#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <string>

#include "nasrl/core/atomic_file.hpp"

namespace nasrl_examples {

// Replaces the file whole (a run killed while writing keeps the previous version).
inline void write_text(const std::filesystem::path& path, const std::string& text) {
  nasrl::core::write_file_atomically(path, text, "write_text");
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
