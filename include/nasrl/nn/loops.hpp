#pragma once
// Element-wise steps of small layers (the GHN's GNN, GRU, LayerNorm and decoders) as plain loops
// over column-major storage, and the few vectorised kernels they share on raw arrays. An Eigen
// expression costs every program that instantiates it dozens of functions per distinct
// expression type; these run as fast and each instantiates Eigen once per scalar type.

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

// x[0:n] = 1 / (1 + exp(-x)) and x[0:n] = tanh(scale * x), with Eigen's vectorised functions.
template <class Scalar>
void sigmoid_in_place(Scalar* x, Index n) {
  auto a = Eigen::Map<Eigen::Array<Scalar, Eigen::Dynamic, 1>>(x, n);
  a = Scalar(1) / (Scalar(1) + (-a).exp());
}
template <class Scalar>
void tanh_in_place(Scalar* x, Index n, Scalar scale = Scalar(1)) {
  auto a = Eigen::Map<Eigen::Array<Scalar, Eigen::Dynamic, 1>>(x, n);
  a = (scale * a).tanh();
}

// A column-major block: `rows` x `cols` at `data` with columns `stride` apart.
template <class Scalar>
using ConstBlock = Eigen::Map<const Matrix<Scalar>, 0, Eigen::OuterStride<>>;
template <class Scalar>
using MutableBlock = Eigen::Map<Matrix<Scalar>, 0, Eigen::OuterStride<>>;

// y[0:cols] = A^T x for the block A (rows x cols) and x[0:rows].
template <class Scalar>
void transposed_times(const Scalar* a, Index rows, Index cols, Index stride, const Scalar* x,
                      Scalar* y) {
  Eigen::Map<Vector<Scalar>>(y, cols).noalias() =
      ConstBlock<Scalar>(a, rows, cols, Eigen::OuterStride<>(stride)).transpose() *
      Eigen::Map<const Vector<Scalar>>(x, rows);
}

// y[0:rows] = A x for the block A (rows x cols) and x[0:cols].
template <class Scalar>
void times(const Scalar* a, Index rows, Index cols, Index stride, const Scalar* x, Scalar* y) {
  Eigen::Map<Vector<Scalar>>(y, rows).noalias() =
      ConstBlock<Scalar>(a, rows, cols, Eigen::OuterStride<>(stride)) *
      Eigen::Map<const Vector<Scalar>>(x, cols);
}

// A += x y^T for the block A (rows x cols), x[0:rows], y[0:cols].
template <class Scalar>
void add_outer(Scalar* a, Index rows, Index cols, Index stride, const Scalar* x, const Scalar* y) {
  MutableBlock<Scalar>(a, rows, cols, Eigen::OuterStride<>(stride)).noalias() +=
      Eigen::Map<const Vector<Scalar>>(x, rows) *
      Eigen::Map<const Vector<Scalar>>(y, cols).transpose();
}

}  // namespace nasrl::nn::loops
