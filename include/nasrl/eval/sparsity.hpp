#pragma once
// Sparsity metrics of seed 003 §3.1 and the falls count of §3.2.1. A unit (one row of an
// outputs x inputs weight matrix) does not consider input i when |w_i| < 10 % of the unit's
// largest |w|; the unit's sparsity is the fraction of inputs it does not consider, a layer's the
// mean over its units. A unit whose weights are all zero considers no input (sparsity 1).

#include <cstddef>

#include "nasrl/core/error.hpp"
#include "nasrl/core/types.hpp"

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
