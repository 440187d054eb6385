#pragma once
// GRUCell with PyTorch's equations (gate order r, z, n in the stacked weights):
//   r = sigmoid(W_ir x + b_ir + W_hr h + b_hr)
//   z = sigmoid(W_iz x + b_iz + W_hz h + b_hz)
//   n = tanh(W_in x + b_in + r * (W_hn h + b_hn))
//   h' = (1 - z) * n + z * h
// forward(x, h) returns h'; backward(dh') accumulates parameter gradients and returns dL/dx, with
// dL/dh available from hidden_grad(). The overloads with explicit workspaces leave the cell
// untouched in the forward pass (const: one cell can run on several threads with separate
// Workspaces) and only read the Workspace in the backward pass, so a caller can keep the forward
// state of many steps (the GHN's message passing) and backpropagate through them later.

#include <cmath>

#include "nasrl/core/init.hpp"
#include "nasrl/core/rng.hpp"
#include "nasrl/nn/activation.hpp"
#include "nasrl/nn/layer.hpp"

namespace nasrl::nn {

template <class Scalar, int In = Dynamic, int Hid = Dynamic>
class GRUCell {
 public:
  using scalar_type = Scalar;
  static constexpr int in_dim = In;
  static constexpr int hidden_dim = Hid;
  static constexpr int out_dim = Hid;
  static constexpr int gate_dim = Hid == Dynamic ? Dynamic : 3 * Hid;
  using InputBatch = Batch<Scalar, In>;
  using HiddenBatch = Batch<Scalar, Hid>;
  using GateBatch = Batch<Scalar, gate_dim>;

  struct Workspace {
    InputBatch input;
    HiddenBatch hidden;
    HiddenBatch reset;
    HiddenBatch update;
    HiddenBatch candidate;
    GateBatch input_gates;   // W_ih x + b_ih
    GateBatch hidden_gates;  // W_hh h + b_hh; its n part is needed for dL/dr
    HiddenBatch output;
  };
  struct GradWorkspace {
    GateBatch input_gates_grad;
    GateBatch hidden_gates_grad;
    InputBatch input_grad;
    HiddenBatch hidden_grad;
  };

  GRUCell() requires(In != Dynamic && Hid != Dynamic) : GRUCell(In, Hid) {}

  GRUCell(Index inputs, Index hidden) {
    core::require(inputs > 0 && hidden > 0, "GRUCell: input size ", inputs, " and hidden size ",
                  hidden, ", expected both positive");
    core::require((In == Dynamic || inputs == In) && (Hid == Dynamic || hidden == Hid),
                  "GRUCell: sizes ", inputs, ", ", hidden, " do not match the compile-time ", In,
                  ", ", Hid);
    weight_ih.resize(3 * hidden, inputs);
    weight_hh.resize(3 * hidden, hidden);
    bias_ih.resize(3 * hidden, 1);
    bias_hh.resize(3 * hidden, 1);
  }

  [[nodiscard]] Index input_size() const { return weight_ih.cols(); }
  [[nodiscard]] Index hidden_size() const { return weight_hh.cols(); }
  [[nodiscard]] Index output_size() const { return hidden_size(); }

  // PyTorch's default: every parameter from U(-1/sqrt(hidden), 1/sqrt(hidden)).
  void init_uniform(core::Rng& rng) {
    visit_params([&](auto& param) { core::init_fan_in_uniform(param.value, rng, hidden_size()); });
  }

  template <class DerivedX, class DerivedH>
  const HiddenBatch& forward(const Eigen::MatrixBase<DerivedX>& x,
                             const Eigen::MatrixBase<DerivedH>& h, Workspace& ws) const {
    require_rows(x, input_size(), "GRUCell::forward (input)");
    require_rows(h, hidden_size(), "GRUCell::forward (hidden state)");
    core::require(x.cols() == h.cols(), "GRUCell::forward: input batch has ", x.cols(),
                  " columns, hidden state has ", h.cols(), ", expected equal batch sizes");
    const Index hid = hidden_size();
    const Index n = x.cols();
    ws.input = x;
    ws.hidden = h;
    ws.input_gates.resize(3 * hid, n);
    ws.hidden_gates.resize(3 * hid, n);
    ws.input_gates.noalias() = weight_ih.value * ws.input;
    ws.input_gates.colwise() += bias_ih.value.col(0);
    ws.hidden_gates.noalias() = weight_hh.value * ws.hidden;
    ws.hidden_gates.colwise() += bias_hh.value.col(0);
    ws.reset = Sigmoid::apply((ws.input_gates.topRows(hid) + ws.hidden_gates.topRows(hid)).array());
    ws.update = Sigmoid::apply(
        (ws.input_gates.middleRows(hid, hid) + ws.hidden_gates.middleRows(hid, hid)).array());
    ws.candidate = (ws.input_gates.bottomRows(hid).array() +
                    ws.reset.array() * ws.hidden_gates.bottomRows(hid).array())
                       .tanh();
    ws.output =
        ((1 - ws.update.array()) * ws.candidate.array() + ws.update.array() * ws.hidden.array())
            .matrix();
    return ws.output;
  }

  // Accumulates parameter gradients from dL/dh'; returns dL/dx and leaves dL/dh in
  // grad_ws.hidden_grad. Requires the forward pass of `ws`.
  template <class Derived>
  const InputBatch& backward(const Eigen::MatrixBase<Derived>& dh_next, const Workspace& ws,
                             GradWorkspace& grad_ws) {
    const Index hid = hidden_size();
    const Index n = ws.output.cols();
    core::require(dh_next.rows() == hid && dh_next.cols() == n, "GRUCell::backward: gradient is ",
                  dh_next.rows(), "x", dh_next.cols(), ", expected ", hid, "x", n,
                  " (the shape of the last forward output)");
    const auto dh = dh_next.array();
    const auto r = ws.reset.array();
    const auto z = ws.update.array();
    const auto c = ws.candidate.array();
    auto& g = grad_ws;
    g.input_gates_grad.resize(3 * hid, n);
    g.hidden_gates_grad.resize(3 * hid, n);
    auto candidate_pre = g.input_gates_grad.bottomRows(hid).array();
    candidate_pre = dh * (1 - z) * (1 - c.square());
    g.hidden_gates_grad.bottomRows(hid).array() = candidate_pre * r;
    g.input_gates_grad.topRows(hid).array() =
        candidate_pre * ws.hidden_gates.bottomRows(hid).array() * r * (1 - r);
    g.input_gates_grad.middleRows(hid, hid).array() = dh * (ws.hidden.array() - c) * z * (1 - z);
    g.hidden_gates_grad.topRows(2 * hid) = g.input_gates_grad.topRows(2 * hid);

    weight_ih.grad.noalias() += g.input_gates_grad * ws.input.transpose();
    bias_ih.grad.col(0) += g.input_gates_grad.rowwise().sum();
    weight_hh.grad.noalias() += g.hidden_gates_grad * ws.hidden.transpose();
    bias_hh.grad.col(0) += g.hidden_gates_grad.rowwise().sum();

    g.input_grad.resize(input_size(), n);
    g.input_grad.noalias() = weight_ih.value.transpose() * g.input_gates_grad;
    g.hidden_grad.resize(hid, n);
    g.hidden_grad = (dh * z).matrix();
    g.hidden_grad.noalias() += weight_hh.value.transpose() * g.hidden_gates_grad;
    return g.input_grad;
  }

  template <class DerivedX, class DerivedH>
  const HiddenBatch& forward(const Eigen::MatrixBase<DerivedX>& x,
                             const Eigen::MatrixBase<DerivedH>& h) {
    return forward(x, h, workspace_);
  }
  template <class Derived>
  const InputBatch& backward(const Eigen::MatrixBase<Derived>& dh_next) {
    return backward(dh_next, workspace_, grad_workspace_);
  }
  // dL/dh of the last backward() without a workspace argument.
  [[nodiscard]] const HiddenBatch& hidden_grad() const { return grad_workspace_.hidden_grad; }

  template <class F>
  void visit_params(F&& f) {
    f(weight_ih);
    f(weight_hh);
    f(bias_ih);
    f(bias_hh);
  }
  template <class F>
  void visit_params(F&& f) const {
    f(weight_ih);
    f(weight_hh);
    f(bias_ih);
    f(bias_hh);
  }

  core::Param<Scalar> weight_ih;
  core::Param<Scalar> weight_hh;
  core::Param<Scalar, Dynamic, 1> bias_ih;
  core::Param<Scalar, Dynamic, 1> bias_hh;

 private:
  Workspace workspace_;
  GradWorkspace grad_workspace_;
};

}  // namespace nasrl::nn
