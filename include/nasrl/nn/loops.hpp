#pragma once
// Element-wise steps of small layers (the GHN's GNN, GRU, LayerNorm and decoders) as plain loops
// over column-major storage. An Eigen expression costs every program that instantiates it dozens
// of functions per distinct expression type; for vectors of 16 to 256 entries these loops run as
// fast and compile in a fraction of the time. Matrix products stay Eigen products.

#include <algorithm>

#include "nasrl/core/types.hpp"

namespace nasrl::nn::loops {

// m(i, j) = max(m(i, j) + bias[i], 0).
template <class Scalar>
void add_bias_relu(Matrix<Scalar>& m, const Scalar* bias) {
  for (Index j = 0; j < m.cols(); ++j) {
    Scalar* column = m.col(j).data();
    for (Index i = 0; i < m.rows(); ++i) column[i] = std::max(column[i] + bias[i], Scalar(0));
  }
}

// grad(i, j) = 0 where the ReLU output(i, j) was not positive.
template <class Scalar>
void relu_backward(Matrix<Scalar>& grad, const Matrix<Scalar>& output) {
  const Scalar* y = output.data();
  Scalar* g = grad.data();
  for (Index k = 0; k < grad.size(); ++k)
    if (!(y[k] > Scalar(0))) g[k] = Scalar(0);
}

// sums[i] += sum over j of m(i, j) (a bias gradient).
template <class Scalar>
void add_row_sums(const Matrix<Scalar>& m, Scalar* sums) {
  for (Index j = 0; j < m.cols(); ++j) {
    const Scalar* column = m.col(j).data();
    for (Index i = 0; i < m.rows(); ++i) sums[i] += column[i];
  }
}

}  // namespace nasrl::nn::loops
