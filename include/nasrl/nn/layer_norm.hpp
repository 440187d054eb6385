#pragma once
// LayerNorm over the feature dimension of each sample (column): y = g * (x - mean) / sqrt(var +
// eps)
// + b, with the biased variance and eps = 1e-5 as in PyTorch. forward/backward keep an internal
// workspace (Layer style); the overloads taking a Workspace are const in the forward pass so that
// several threads can run one LayerNorm with their own workspaces.

#include <cmath>

#include "nasrl/nn/layer.hpp"

namespace nasrl::nn {

template <class Scalar, int Dim = Dynamic>
class LayerNorm {
 public:
  using scalar_type = Scalar;
  static constexpr int in_dim = Dim;
  static constexpr int out_dim = Dim;
  using BatchType = Batch<Scalar, Dim>;
  static constexpr double epsilon = 1e-5;

  struct Workspace {
    BatchType normalized;                // (x - mean) / std, what backward needs
    Matrix<Scalar, 1, Dynamic> inv_std;  // per column
    BatchType output;
    BatchType input_grad;
  };

  LayerNorm() requires(Dim != Dynamic) : LayerNorm(Dim) {}

  explicit LayerNorm(Index dim) {
    core::require(dim > 0, "LayerNorm: dimension ", dim, ", expected a positive size");
    core::require(Dim == Dynamic || dim == Dim, "LayerNorm: dimension ", dim,
                  " does not match the compile-time ", Dim);
    gain.resize(dim, 1);
    bias.resize(dim, 1);
    gain.value.setOnes();
  }

  [[nodiscard]] Index input_size() const { return gain.rows(); }
  [[nodiscard]] Index output_size() const { return gain.rows(); }

  template <class Derived>
  const BatchType& forward(const Eigen::MatrixBase<Derived>& x, Workspace& ws) const {
    require_rows(x, input_size(), "LayerNorm::forward");
    const Index n = x.cols();
    ws.normalized.resize(input_size(), n);
    ws.inv_std.resize(1, n);
    ws.output.resize(input_size(), n);
    for (Index j = 0; j < n; ++j) {
      const Scalar mean = x.col(j).mean();
      ws.normalized.col(j) = x.col(j).array() - mean;
      const Scalar variance = ws.normalized.col(j).squaredNorm() / Scalar(input_size());
      ws.inv_std(j) = Scalar(1) / std::sqrt(variance + Scalar(epsilon));
      ws.normalized.col(j) *= ws.inv_std(j);
    }
    ws.output = (ws.normalized.array().colwise() * gain.value.col(0).array()).colwise() +
                bias.value.col(0).array();
    return ws.output;
  }

  // Accumulates dL/dgain, dL/dbias; returns dL/dx. Requires the forward pass of `ws`.
  template <class Derived>
  const BatchType& backward(const Eigen::MatrixBase<Derived>& dy, Workspace& ws) {
    core::require(dy.rows() == input_size() && dy.cols() == ws.normalized.cols(),
                  "LayerNorm::backward: gradient is ", dy.rows(), "x", dy.cols(), ", expected ",
                  input_size(), "x", ws.normalized.cols(),
                  " (the shape of the last forward output)");
    gain.grad.col(0) += (dy.array() * ws.normalized.array()).rowwise().sum().matrix();
    bias.grad.col(0) += dy.rowwise().sum();
    const Index n = dy.cols();
    const Scalar inv_dim = Scalar(1) / Scalar(input_size());
    ws.input_grad.resize(input_size(), n);
    for (Index j = 0; j < n; ++j) {
      // d(normalized) = g * dy; dx = inv_std * (dn - mean(dn) - normalized * mean(dn * normalized))
      ws.input_grad.col(j) = gain.value.col(0).cwiseProduct(dy.col(j));
      const Scalar mean_grad = ws.input_grad.col(j).sum() * inv_dim;
      const Scalar mean_grad_dot = ws.input_grad.col(j).dot(ws.normalized.col(j)) * inv_dim;
      ws.input_grad.col(j) = ws.inv_std(j) * (ws.input_grad.col(j).array() - mean_grad -
                                              ws.normalized.col(j).array() * mean_grad_dot)
                                                 .matrix();
    }
    return ws.input_grad;
  }

  template <class Derived>
  const BatchType& forward(const Eigen::MatrixBase<Derived>& x) {
    return forward(x, workspace_);
  }
  template <class Derived>
  const BatchType& backward(const Eigen::MatrixBase<Derived>& dy) {
    return backward(dy, workspace_);
  }

  template <class F>
  void visit_params(F&& f) {
    f(gain);
    f(bias);
  }

  core::Param<Scalar, Dim, 1> gain;
  core::Param<Scalar, Dim, 1> bias;

 private:
  Workspace workspace_;
};

}  // namespace nasrl::nn
