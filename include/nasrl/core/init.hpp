#pragma once
// Weight initialisers: orthogonal with gain (Saxe et al.; as PyTorch's orthogonal_), fan-in
// uniform (PyTorch's default for Linear), zeros.

#include <cmath>
#include <utility>
#include <vector>

#include "nasrl/core/rng.hpp"
#include "nasrl/core/types.hpp"

namespace nasrl::core {

// The Q factor of a QR decomposition of `a` (tall: rows >= cols) whose R has a positive
// diagonal, i.e. Q with the sign fix that makes orthogonal init uniform over orthogonal matrices.
// Classical Gram-Schmidt applied twice per column is orthogonal to rounding error for any
// matrix of full column rank (a Gaussian one almost surely) and, unlike Eigen's blocked
// HouseholderQR, costs next to nothing to compile (that one added ~5 s at -O2 to every program
// that initialises a layer; plain loops, as it runs once per layer). Both give the same Q up to
// rounding: it is unique.
inline Matrix<double> orthonormal_columns(Matrix<double> a) {
  const Index rows = a.rows();
  std::vector<double> coefficients;
  for (Index j = 0; j < a.cols(); ++j) {
    double* column = a.col(j).data();
    for (int pass = 0; pass < 2; ++pass) {
      coefficients.assign(static_cast<std::size_t>(j), 0.0);
      for (Index k = 0; k < j; ++k) {
        const double* previous = a.col(k).data();
        for (Index i = 0; i < rows; ++i)
          coefficients[static_cast<std::size_t>(k)] += previous[i] * column[i];
      }
      for (Index k = 0; k < j; ++k) {
        const double* previous = a.col(k).data();
        for (Index i = 0; i < rows; ++i)
          column[i] -= previous[i] * coefficients[static_cast<std::size_t>(k)];
      }
    }
    double squares = 0.0;
    for (Index i = 0; i < rows; ++i) squares += column[i] * column[i];
    const double norm = std::sqrt(squares);
    for (Index i = 0; i < rows; ++i) column[i] /= norm;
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
  const Matrix<double> q = orthonormal_columns(std::move(gaussian));
  using S = typename Derived::Scalar;
  for (Index j = 0; j < cols; ++j)
    for (Index i = 0; i < rows; ++i)
      weights(i, j) = static_cast<S>(gain * (tall ? q(i, j) : q(j, i)));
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
