#pragma once
// LinearRelu: Y = max(W X + b, 0) on the caller's storage, the const forward(x, y) form of a dense
// ReLU layer for components that run one layer from several threads and keep the activations
// themselves (the GHN's weight and bias decoders). Its element-wise steps are the plain loops of
// nn/loops.hpp, not Dense's Eigen expressions: they instantiate Eigen once per scalar type in
// every program that trains a GHN, and they keep the GHN's estimates bitwise as they were.

#include "nasrl/core/init.hpp"
#include "nasrl/core/param.hpp"
#include "nasrl/core/rng.hpp"
#include "nasrl/core/types.hpp"
#include "nasrl/nn/loops.hpp"

namespace nasrl::nn {

template <class Scalar>
struct LinearRelu {
  LinearRelu(Index inputs, Index outputs) : weight(outputs, inputs), bias(outputs, 1) {}

  // PyTorch's default for Linear: weight, then bias, from U(-1/sqrt(fan_in), 1/sqrt(fan_in)).
  void init_fan_in_uniform(core::Rng& rng) {
    core::init_fan_in_uniform(weight.value, rng, weight.cols());
    core::init_fan_in_uniform(bias.value, rng, weight.cols());
  }

  // y = max(W x + b, 0), one column per sample.
  void forward(const Matrix<Scalar>& x, Matrix<Scalar>& y) const {
    y.resize(weight.rows(), x.cols());
    y.noalias() = weight.value * x;
    loops::add_bias_relu(y, bias.value.data());
  }

  // From dL/dy in `dy` (given the forward's x and y): dy becomes dL/d(W x + b), the weight and
  // bias gradients accumulate, dx = Wᵀ dy.
  void backward(const Matrix<Scalar>& x, const Matrix<Scalar>& y, Matrix<Scalar>& dy,
                Matrix<Scalar>& dx) {
    loops::relu_backward(dy, y);
    weight.grad.noalias() += dy * x.transpose();
    loops::add_row_sums(dy, bias.grad.data());
    dx.resize(weight.cols(), dy.cols());
    dx.noalias() = weight.value.transpose() * dy;
  }

  template <class F>
  void visit_params(F&& f) {
    f(weight);
    f(bias);
  }
  template <class F>
  void visit_params(F&& f) const {
    f(weight);
    f(bias);
  }

  core::Param<Scalar> weight;
  core::Param<Scalar, Dynamic, 1> bias;
};

}  // namespace nasrl::nn
