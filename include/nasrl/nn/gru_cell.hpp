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
#include "nasrl/nn/layer.hpp"
#include "nasrl/nn/loops.hpp"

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
    ws.input = x;
    ws.hidden = h;
    forward_gates(ws);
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
    grad_ws.hidden_grad = dh_next;  // dL/dh' for now; backward_gates turns it into dL/dh
    backward_gates(ws, grad_ws);
    return grad_ws.input_grad;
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
  // The gates from ws.input and ws.hidden. Element-wise work is written as loops over plain
  // matrices (and the shared vectorised sigmoid and tanh): Eigen expressions of a dozen distinct
  // types cost every program that trains a GHN hundreds of template instantiations.
  void forward_gates(Workspace& ws) const {
    const Index hid = hidden_size();
    const Index n = ws.input.cols();
    ws.input_gates.resize(3 * hid, n);
    ws.hidden_gates.resize(3 * hid, n);
    ws.input_gates.noalias() = weight_ih.value * ws.input;
    ws.hidden_gates.noalias() = weight_hh.value * ws.hidden;
    for (auto* m : {&ws.reset, &ws.update, &ws.candidate, &ws.output}) m->resize(hid, n);
    const Scalar* b_ih = bias_ih.value.data();
    const Scalar* b_hh = bias_hh.value.data();
    for (Index j = 0; j < n; ++j) {
      Scalar* in_gates = ws.input_gates.col(j).data();
      Scalar* hid_gates = ws.hidden_gates.col(j).data();
      for (Index i = 0; i < 3 * hid; ++i) {
        in_gates[i] += b_ih[i];
        hid_gates[i] += b_hh[i];
      }
      for (Index i = 0; i < hid; ++i) {
        ws.reset(i, j) = in_gates[i] + hid_gates[i];
        ws.update(i, j) = in_gates[hid + i] + hid_gates[hid + i];
      }
    }
    loops::sigmoid_in_place(ws.reset.data(), ws.reset.size());
    loops::sigmoid_in_place(ws.update.data(), ws.update.size());
    for (Index j = 0; j < n; ++j)
      for (Index i = 0; i < hid; ++i)
        ws.candidate(i, j) =
            ws.input_gates(2 * hid + i, j) + ws.reset(i, j) * ws.hidden_gates(2 * hid + i, j);
    loops::tanh_in_place(ws.candidate.data(), ws.candidate.size());
    for (Index j = 0; j < n; ++j)
      for (Index i = 0; i < hid; ++i)
        ws.output(i, j) =
            (Scalar(1) - ws.update(i, j)) * ws.candidate(i, j) + ws.update(i, j) * ws.hidden(i, j);
  }

  // From dL/dh' in g.hidden_grad: the gate gradients, the parameter gradients, dL/dx in
  // g.input_grad and dL/dh in g.hidden_grad.
  void backward_gates(const Workspace& ws, GradWorkspace& g) {
    const Index hid = hidden_size();
    const Index n = ws.output.cols();
    g.input_gates_grad.resize(3 * hid, n);
    g.hidden_gates_grad.resize(3 * hid, n);
    for (Index j = 0; j < n; ++j) {
      Scalar* in_grad = g.input_gates_grad.col(j).data();
      Scalar* hid_grad = g.hidden_gates_grad.col(j).data();
      for (Index i = 0; i < hid; ++i) {
        const Scalar dh = g.hidden_grad(i, j);
        const Scalar r = ws.reset(i, j);
        const Scalar z = ws.update(i, j);
        const Scalar c = ws.candidate(i, j);
        const Scalar candidate_pre = dh * (Scalar(1) - z) * (Scalar(1) - c * c);
        in_grad[2 * hid + i] = candidate_pre;
        hid_grad[2 * hid + i] = candidate_pre * r;
        in_grad[i] = candidate_pre * ws.hidden_gates(2 * hid + i, j) * r * (Scalar(1) - r);
        in_grad[hid + i] = dh * (ws.hidden(i, j) - c) * z * (Scalar(1) - z);
        hid_grad[i] = in_grad[i];
        hid_grad[hid + i] = in_grad[hid + i];
        g.hidden_grad(i, j) = dh * z;
      }
    }
    weight_ih.grad.noalias() += g.input_gates_grad * ws.input.transpose();
    weight_hh.grad.noalias() += g.hidden_gates_grad * ws.hidden.transpose();
    for (Index j = 0; j < n; ++j)
      for (Index i = 0; i < 3 * hid; ++i) {
        bias_ih.grad(i, 0) += g.input_gates_grad(i, j);
        bias_hh.grad(i, 0) += g.hidden_gates_grad(i, j);
      }
    g.input_grad.resize(input_size(), n);
    g.input_grad.noalias() = weight_ih.value.transpose() * g.input_gates_grad;
    g.hidden_grad.noalias() += weight_hh.value.transpose() * g.hidden_gates_grad;
  }

  Workspace workspace_;
  GradWorkspace grad_workspace_;
};

}  // namespace nasrl::nn
