#pragma once
// A CSV log cut back to a checkpoint: the rows whose first column (an iteration or env-step count)
// is at most a bound. A run resumed from a checkpoint runs the later iterations again, so it keeps
// only these and logs the rest once more.

#include <charconv>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>

#include "nasrl/core/atomic_file.hpp"
#include "nasrl/core/error.hpp"

namespace nasrl::core {

// Whether all of `text` is a number of type T (std::from_chars: no spaces, nothing after it).
template <class T>
bool parse_csv_cell(std::string_view text, T& value) {
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  return error == std::errc() && end == text.data() + text.size();
}

// The rows without the header. A last line without its newline is a row torn by a kill while it
// was appended, and is left out; a first column that is not an integer is an error naming it.
inline std::string csv_rows_up_to(const std::filesystem::path& path, long last) {
  std::ifstream in(path);
  std::string line;
  std::string rows;
  long line_number = 1;
  for (bool header = true; std::getline(in, line); header = false, ++line_number) {
    if (header || in.eof() || line.empty()) continue;
    const std::string first = line.substr(0, line.find(','));
    long value = 0;
    require(parse_csv_cell(first, value), "csv_rows_up_to: '", path.string(), "' line ",
            line_number, " starts with '", first, "', expected an iteration or env-step count");
    if (value <= last) rows += line + "\n";
  }
  return rows;
}

// The file's header and csv_rows_up_to(path, last); nothing for a missing or empty file.
inline std::optional<std::string> csv_cut_back(const std::filesystem::path& path, long last) {
  std::ifstream in(path);
  std::string header;
  if (!std::getline(in, header)) return std::nullopt;
  in.close();
  return header + "\n" + csv_rows_up_to(path, last);
}

// Rewrites `path` (atomically) as csv_cut_back(path, last); a missing or empty file stays as it is.
inline void keep_csv_rows_up_to(const std::filesystem::path& path, long last) {
  if (const auto text = csv_cut_back(path, last))
    write_file_atomically(path, *text, "keep_csv_rows_up_to");
}

}  // namespace nasrl::core
