#pragma once
// Output files every example writes: a text file, a JSON file read back, and a gnuplot figure
// drawn from its script.

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>

#include "nasrl/core/atomic_file.hpp"
#include "nasrl/core/error.hpp"

namespace nasrl_examples {

// Replaces the file whole (a run killed while writing keeps the previous version), through a
// temporary of this process: processes sharing a study folder may write the same file at once.
inline void write_text(const std::filesystem::path& path, const std::string& text) {
  nasrl::core::write_file_atomically(path, text, "write_text", ".tmp" + std::to_string(::getpid()));
}

// A JSON file an earlier run wrote; an unreadable or damaged one is an error naming it.
inline nlohmann::json read_json(const std::filesystem::path& path) {
  std::ifstream in(path);
  nasrl::core::require(static_cast<bool>(in), "cannot read '", path.string(), "'");
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& error) {
    nasrl::core::fail("'", path.string(), "' is not valid JSON (", error.what(),
                      "): delete it to redo that part of the run");
  }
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
