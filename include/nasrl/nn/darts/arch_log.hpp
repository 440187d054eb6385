#pragma once
// ArchWeightLog: α's softmax weights per cell, edge and op, one CSV row per training iteration
// (docs/design.md §7 "a CSV per edge/op"). Call write() from the PPO trainer's iteration callback.

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "nasrl/core/csv_rows.hpp"
#include "nasrl/core/error.hpp"
#include "nasrl/nn/darts/supernet.hpp"

namespace nasrl::nn::darts {

class ArchWeightLog {
 public:
  // Creates (truncates) the file; the header is written with the first row.
  explicit ArchWeightLog(const std::filesystem::path& path)
      : path_(path.string()), out_(path, std::ios::trunc) {
    core::require(static_cast<bool>(out_), "ArchWeightLog: cannot open '", path_, "' for writing");
  }

  // Continues the log of a run resumed from its checkpoint at `last_iteration`: keeps the header
  // and the rows up to that iteration (the file replaced whole, a row torn by a kill dropped),
  // then appends. A missing file, or one without a complete log header, starts a new log.
  ArchWeightLog(const std::filesystem::path& path, long last_iteration) : path_(path.string()) {
    {
      std::ifstream in(path);
      std::string header;
      if (std::getline(in, header) && !in.eof()) {
        const auto commas = std::count(header.begin(), header.end(), ',');
        if (commas >= 2) columns_ = static_cast<std::size_t>(commas - 1);
      }
    }
    if (columns_ > 0) core::keep_csv_rows_up_to(path, last_iteration);
    out_.open(path, columns_ > 0 ? std::ios::app : std::ios::trunc);
    core::require(static_cast<bool>(out_), "ArchWeightLog: cannot open '", path_, "' for writing");
  }

  // Columns: iteration, env_steps, then ArchWeight::column_name() of every weight, e.g.
  // c0_n1_from0_dense_relu. Every row must list the same weights as the first.
  void write(long iteration, long env_steps, const std::vector<ArchWeight>& weights) {
    if (columns_ == 0) {
      out_ << "iteration,env_steps";
      for (const auto& weight : weights) out_ << ',' << weight.column_name();
      out_ << '\n';
      columns_ = weights.size();
    }
    core::require(weights.size() == columns_, "ArchWeightLog::write: ", weights.size(),
                  " weights, expected the ", columns_, " columns of the header of '", path_, "'");
    out_ << iteration << ',' << env_steps;
    for (const auto& weight : weights) out_ << ',' << weight.weight;
    out_ << '\n';
    out_.flush();
    core::require(static_cast<bool>(out_), "ArchWeightLog: writing '", path_, "' failed");
  }

  template <class Model>
  requires requires(const Model& model) { model.arch_weights(); }
  void write(long iteration, long env_steps, const Model& model) {
    write(iteration, env_steps, model.arch_weights());
  }

  [[nodiscard]] const std::string& path() const { return path_; }

 private:
  std::string path_;
  std::ofstream out_;
  std::size_t columns_ = 0;
};

}  // namespace nasrl::nn::darts
