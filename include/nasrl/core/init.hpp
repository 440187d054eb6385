#pragma once
// Weight initialisers: orthogonal with gain (Saxe et al.; as PyTorch's orthogonal_), fan-in
// uniform (PyTorch's default for Linear), zeros.

#include <Eigen/QR>
#include <cmath>

#include "nasrl/core/rng.hpp"
#include "nasrl/core/types.hpp"

namespace nasrl::core {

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
  Eigen::HouseholderQR<Matrix<double>> qr(gaussian);
  Matrix<double> q = qr.householderQ() * Matrix<double>::Identity(big, small);
  // Sign fix so that the distribution is uniform over orthogonal matrices.
  for (Index j = 0; j < small; ++j)
    if (qr.matrixQR()(j, j) < 0) q.col(j) = -q.col(j);
  q *= gain;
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
