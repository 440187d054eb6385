#pragma once
// The evaluation table: one row per evaluated policy (an architecture of a search space, or a
// fixed-architecture PPO baseline), and its CSV form for plots and later analysis.

#include <cstddef>
#include <cstdio>
#include <filesystem>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "nasrl/core/atomic_file.hpp"
#include "nasrl/core/error.hpp"
#include "nasrl/core/types.hpp"

namespace nasrl::eval {

struct ArchitectureResult {
  std::size_t index = 0;  // position in what was evaluated (the search-space index for a GHN)
  std::string arch;       // hidden widths, "128-32-32" ("linear" without hidden layers)
  Index params = 0;       // weights + biases of the whole policy, obs -> ... -> act
  double mean_return = 0.0;
  double std_return = 0.0;  // population standard deviation over the episodes
  int episodes = 0;
  std::map<std::string, double> metrics;  // environment metrics averaged over the episodes
};

using ResultTable = std::vector<ArchitectureResult>;

namespace detail {

inline std::string csv_number(double value) {
  char text[40];
  std::snprintf(text, sizeof(text), "%.10g", value);
  return text;
}

}  // namespace detail

// Columns: index, arch, params, mean_return, std_return, episodes, then every metric name that
// occurs in the table (sorted); a row without that metric leaves the cell empty.
inline void write_csv(const ResultTable& table, const std::filesystem::path& path) {
  std::set<std::string> metric_names;
  for (const auto& row : table)
    for (const auto& [name, value] : row.metrics) {
      core::require(name.find_first_of(",\"\n") == std::string::npos, "write_csv: metric name '",
                    name, "' contains a comma, quote or newline, expected a plain column name");
      metric_names.insert(name);
    }
  std::string text = "index,arch,params,mean_return,std_return,episodes";
  for (const auto& name : metric_names) text += "," + name;
  text += "\n";
  for (const auto& row : table) {
    core::require(row.arch.find_first_of(",\"\n") == std::string::npos, "write_csv: arch '",
                  row.arch, "' of row ", row.index, " contains a comma, quote or newline");
    text += std::to_string(row.index) + "," + row.arch + "," + std::to_string(row.params) + "," +
            detail::csv_number(row.mean_return) + "," + detail::csv_number(row.std_return) + "," +
            std::to_string(row.episodes);
    for (const auto& name : metric_names) {
      text += ",";
      if (const auto found = row.metrics.find(name); found != row.metrics.end())
        text += detail::csv_number(found->second);
    }
    text += "\n";
  }
  core::write_file_atomically(path, text, "write_csv");
}

}  // namespace nasrl::eval
