#pragma once
// Sparsity metrics of seed 003 §3.1 and the falls count of §3.2.1. A unit (one row of an
// outputs x inputs weight matrix) does not consider input i when |w_i| < 10 % of the unit's
// largest |w|; the unit's sparsity is the fraction of inputs it does not consider, a layer's the
// mean over its units. A unit whose weights are all zero considers no input (sparsity 1).
// SparsityRecorder keeps these for chosen layers over training (seed Fig. 3) and writes a CSV.

#include <cstddef>
#include <filesystem>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "nasrl/core/atomic_file.hpp"
#include "nasrl/core/error.hpp"
#include "nasrl/core/types.hpp"
#include "nasrl/eval/table.hpp"

namespace nasrl::eval {

inline constexpr double considered_fraction_of_max = 0.1;

template <class Derived>
double unit_sparsity(const Eigen::MatrixBase<Derived>& unit_weights) {
  core::require(unit_weights.size() > 0, "unit_sparsity: the unit has no weights, expected >= 1");
  const auto magnitudes = unit_weights.derived().template cast<double>().array().abs().eval();
  const double largest = magnitudes.maxCoeff();
  if (largest == 0.0) return 1.0;
  const double threshold = considered_fraction_of_max * largest;
  return static_cast<double>((magnitudes < threshold).count()) /
         static_cast<double>(magnitudes.size());
}

// weights: outputs x inputs (the nn layout, one unit per row).
template <class Derived>
double layer_sparsity(const Eigen::MatrixBase<Derived>& weights) {
  core::require(weights.rows() > 0 && weights.cols() > 0, "layer_sparsity: weights are ",
                weights.rows(), "x", weights.cols(), ", expected at least one unit and input");
  double sum = 0;
  for (Index j = 0; j < weights.rows(); ++j) sum += unit_sparsity(weights.row(j));
  return sum / static_cast<double>(weights.rows());
}

// Official (graph-theory) sparsity: the fraction of exactly zero entries.
template <class Derived>
double zero_fraction(const Eigen::MatrixBase<Derived>& weights) {
  core::require(weights.size() > 0, "zero_fraction: empty matrix, expected >= 1 entry");
  return static_cast<double>((weights.array() == typename Derived::Scalar(0)).count()) /
         static_cast<double>(weights.size());
}

// Sparsity of chosen layers over training: record() takes the weights each layer applies
// (outputs x inputs; e.g. A ⊙ W for an attention layer, the masked matrix for a MaskedDense),
// typically from the trainer's per-iteration callback.
struct SparsityRecord {
  long env_steps = 0;
  std::vector<std::vector<double>> unit_sparsity;  // per layer, per unit
  std::vector<double> layer_sparsity;              // per layer: the mean over its units
  std::vector<double> zero_fraction;               // per layer: exactly zero entries
};

class SparsityRecorder {
 public:
  explicit SparsityRecorder(std::vector<std::string> layer_names) : names_(std::move(layer_names)) {
    core::require(!names_.empty(), "SparsityRecorder: no layer names, expected >= 1");
    for (const auto& name : names_)
      core::require(!name.empty() && name.find_first_of(",\n\"") == std::string::npos,
                    "SparsityRecorder: layer name '", name,
                    "', expected a non-empty name without commas, quotes or newlines");
  }

  void record(long env_steps, const std::vector<Matrix<double>>& weights) {
    core::require(weights.size() == names_.size(), "SparsityRecorder::record: ", weights.size(),
                  " weight matrices, expected one per layer (", names_.size(), ")");
    core::require(records_.empty() || env_steps >= records_.back().env_steps,
                  "SparsityRecorder::record: env_steps ", env_steps, " after ",
                  records_.empty() ? 0 : records_.back().env_steps, ", expected non-decreasing");
    SparsityRecord entry;
    entry.env_steps = env_steps;
    for (const auto& w : weights) {
      std::vector<double> units;
      for (Index j = 0; j < w.rows(); ++j) units.push_back(unit_sparsity(w.row(j)));
      entry.layer_sparsity.push_back(layer_sparsity(w));
      entry.zero_fraction.push_back(zero_fraction(w));
      entry.unit_sparsity.push_back(std::move(units));
    }
    records_.push_back(std::move(entry));
  }

  [[nodiscard]] const std::vector<std::string>& layer_names() const { return names_; }
  [[nodiscard]] const std::vector<SparsityRecord>& records() const { return records_; }

  // Columns: env_steps, then <layer>_sparsity and <layer>_zero_fraction for each layer.
  [[nodiscard]] std::string csv() const {
    std::ostringstream out;
    out << "env_steps";
    for (const auto& name : names_) out << ',' << name << "_sparsity," << name << "_zero_fraction";
    out << '\n';
    for (const auto& entry : records_) {
      out << entry.env_steps;
      for (std::size_t l = 0; l < names_.size(); ++l)
        out << ',' << detail::csv_number(entry.layer_sparsity[l]) << ','
            << detail::csv_number(entry.zero_fraction[l]);
      out << '\n';
    }
    return out.str();
  }

  // Replaces `path` whole (temporary file + rename).
  void write_csv(const std::filesystem::path& path) const {
    core::write_file_atomically(path, csv(), "SparsityRecorder::write_csv");
  }

 private:
  std::vector<std::string> names_;
  std::vector<SparsityRecord> records_;
};

// Episodes that ended in a fall, from any range of per-episode infos with a `fell` flag (the
// walker's WalkerInfo at the last step of each episode).
template <class Range>
Index count_falls(const Range& final_infos) {
  Index falls = 0;
  for (const auto& info : final_infos)
    if (info.fell) ++falls;
  return falls;
}

}  // namespace nasrl::eval
