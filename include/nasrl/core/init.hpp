#pragma once
// Weight initialisers: orthogonal with gain (Saxe et al.; as PyTorch's orthogonal_), fan-in
// uniform (PyTorch's default for Linear), zeros.

#include <cmath>
#include <utility>

#include "nasrl/core/rng.hpp"
#include "nasrl/core/types.hpp"

namespace nasrl::core {

// The Q factor of a QR decomposition of `a` (tall: rows >= cols) whose R has a positive
// diagonal, i.e. Q with the sign fix that makes orthogonal init uniform over orthogonal matrices.
// Classical Gram-Schmidt applied twice per column is orthogonal to rounding error for any
// matrix of full column rank (a Gaussian one almost surely) and, unlike Eigen's blocked
// HouseholderQR, costs next to nothing to compile (that one added ~5 s at -O2 to every program
// that initialises a layer). Both give the same Q up to rounding: it is unique.
inline Matrix<double> orthonormal_columns(Matrix<double> a) {
  Vector<double> coefficients;
  for (Index j = 0; j < a.cols(); ++j) {
    auto column = a.col(j);
    for (int pass = 0; pass < 2; ++pass) {
      coefficients.noalias() = a.leftCols(j).transpose() * column;
      column.noalias() -= a.leftCols(j) * coefficients;
    }
    column /= column.norm();
  }
  return a;
}

// Fills `weights` (rows x cols) with a (semi-)orthogonal matrix scaled by gain: the rows are
// orthonormal when rows <= cols, the columns otherwise.
template <class Derived>
void init_orthogonal(Eigen::MatrixBase<Derived>& weights, Rng& rng, double gain = 1.0) {
  const Index rows = weights.rows();
  const Index cols = weights.cols();
  if (rows == 0 || cols == 0) return;
  const bool tall = rows >= cols;
  const Index big = tall ? rows : cols;
  const Index small = tall ? cols : rows;
  Matrix<double> gaussian(big, small);
  for (Index j = 0; j < small; ++j)
    for (Index i = 0; i < big; ++i) gaussian(i, j) = rng.normal();
  const Matrix<double> q = gain * orthonormal_columns(std::move(gaussian));
  using S = typename Derived::Scalar;
  if (tall)
    weights = q.cast<S>();
  else
    weights = q.transpose().cast<S>();
}

template <class Derived>
void init_fan_in_uniform(Eigen::MatrixBase<Derived>& weights, Rng& rng, Index fan_in) {
  const double bound = fan_in > 0 ? 1.0 / std::sqrt(static_cast<double>(fan_in)) : 0.0;
  using S = typename Derived::Scalar;
  for (Index j = 0; j < weights.cols(); ++j)
    for (Index i = 0; i < weights.rows(); ++i)
      weights(i, j) = static_cast<S>(rng.uniform(-bound, bound));
}

template <class Derived>
void init_zeros(Eigen::MatrixBase<Derived>& weights) {
  weights.setZero();
}

}  // namespace nasrl::core
