#pragma once
// LayerNorm over the feature dimension of each sample (column):
//   y = g * (x - mean) / sqrt(var + eps) + b,
// with the biased variance and eps = 1e-5 as in PyTorch. forward/backward keep an internal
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
    ws.normalized = x;
    normalize(ws);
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
    grad_ws.input_grad = dy;  // dL/dy for now; backward_columns turns it into dL/dx
    backward_columns(ws, grad_ws);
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
  // Loops over plain matrices rather than Eigen expressions: the columns are short (the GHN's 16
  // features) and every distinct expression would be instantiated in every program using it.
  void normalize(Workspace& ws) const {
    const Index dim = input_size();
    const Index n = ws.normalized.cols();
    ws.inv_std.resize(1, n);
    ws.output.resize(dim, n);
    for (Index j = 0; j < n; ++j) {
      Scalar* column = ws.normalized.col(j).data();
      Scalar sum = 0;
      for (Index i = 0; i < dim; ++i) sum += column[i];
      const Scalar mean = sum / Scalar(dim);
      Scalar squares = 0;
      for (Index i = 0; i < dim; ++i) {
        column[i] -= mean;
        squares += column[i] * column[i];
      }
      const Scalar inv_std = Scalar(1) / std::sqrt(squares / Scalar(dim) + Scalar(epsilon));
      ws.inv_std(j) = inv_std;
      for (Index i = 0; i < dim; ++i) {
        column[i] *= inv_std;
        ws.output(i, j) = column[i] * gain.value(i, 0) + bias.value(i, 0);
      }
    }
  }

  // From dL/dy in g.input_grad to dL/dx there, accumulating dL/dgain and dL/dbias.
  // d(normalized) = g * dy; dx = inv_std * (dn - mean(dn) - normalized * mean(dn * normalized)).
  void backward_columns(const Workspace& ws, GradWorkspace& g) {
    const Index dim = input_size();
    const Index n = ws.normalized.cols();
    for (Index j = 0; j < n; ++j) {
      Scalar* column = g.input_grad.col(j).data();
      const Scalar* normalized = ws.normalized.col(j).data();
      Scalar sum = 0;
      Scalar dot = 0;
      for (Index i = 0; i < dim; ++i) {
        gain.grad(i, 0) += column[i] * normalized[i];
        bias.grad(i, 0) += column[i];
        column[i] *= gain.value(i, 0);
        sum += column[i];
        dot += column[i] * normalized[i];
      }
      const Scalar mean_grad = sum / Scalar(dim);
      const Scalar mean_grad_dot = dot / Scalar(dim);
      for (Index i = 0; i < dim; ++i)
        column[i] = ws.inv_std(j) * (column[i] - mean_grad - normalized[i] * mean_grad_dot);
    }
  }

  Workspace workspace_;
  GradWorkspace grad_workspace_;
};

}  // namespace nasrl::nn
