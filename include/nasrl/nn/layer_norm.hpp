#pragma once
// LayerNorm over the feature dimension of each sample (column): y = g * (x - mean) / sqrt(var +
// eps)
// + b, with the biased variance and eps = 1e-5 as in PyTorch. forward/backward keep an internal
// workspace (Layer style). The overloads with explicit workspaces leave the layer untouched in the
// forward pass (const: several threads may run one LayerNorm with their own Workspace) and read
// that Workspace without changing it in the backward pass, so a caller can keep many forward
// passes (one per graph node, per architecture) and backpropagate through each later.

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
  };
  struct GradWorkspace {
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
  const BatchType& backward(const Eigen::MatrixBase<Derived>& dy, const Workspace& ws,
                            GradWorkspace& grad_ws) {
    core::require(dy.rows() == input_size() && dy.cols() == ws.normalized.cols(),
                  "LayerNorm::backward: gradient is ", dy.rows(), "x", dy.cols(), ", expected ",
                  input_size(), "x", ws.normalized.cols(),
                  " (the shape of the last forward output)");
    gain.grad.col(0) += (dy.array() * ws.normalized.array()).rowwise().sum().matrix();
    bias.grad.col(0) += dy.rowwise().sum();
    const Index n = dy.cols();
    const Scalar inv_dim = Scalar(1) / Scalar(input_size());
    grad_ws.input_grad.resize(input_size(), n);
    for (Index j = 0; j < n; ++j) {
      // d(normalized) = g * dy; dx = inv_std * (dn - mean(dn) - normalized * mean(dn * normalized))
      grad_ws.input_grad.col(j) = gain.value.col(0).cwiseProduct(dy.col(j));
      const Scalar mean_grad = grad_ws.input_grad.col(j).sum() * inv_dim;
      const Scalar mean_grad_dot = grad_ws.input_grad.col(j).dot(ws.normalized.col(j)) * inv_dim;
      grad_ws.input_grad.col(j) = ws.inv_std(j) * (grad_ws.input_grad.col(j).array() - mean_grad -
                                                   ws.normalized.col(j).array() * mean_grad_dot)
                                                      .matrix();
    }
    return grad_ws.input_grad;
  }

  template <class Derived>
  const BatchType& forward(const Eigen::MatrixBase<Derived>& x) {
    return forward(x, workspace_);
  }
  template <class Derived>
  const BatchType& backward(const Eigen::MatrixBase<Derived>& dy) {
    return backward(dy, workspace_, grad_workspace_);
  }

  template <class F>
  void visit_params(F&& f) {
    f(gain);
    f(bias);
  }
  template <class F>
  void visit_params(F&& f) const {
    f(gain);
    f(bias);
  }

  core::Param<Scalar, Dynamic, 1> gain;
  core::Param<Scalar, Dynamic, 1> bias;

 private:
  Workspace workspace_;
  GradWorkspace grad_workspace_;
};

}  // namespace nasrl::nn
