#pragma once
// Dense: Y = act(W X + b). In/Out are compile-time sizes or Dynamic (sizes given at
// construction). The activation is fused so that one pass over the output serves both.
// The workspaces come in two slots, each kept for the batch width it last served: a trainer that
// alternates between two widths (acting on the environments, updating on minibatches) reuses both
// instead of reallocating at every switch.

#include <array>

#include "nasrl/core/init.hpp"
#include "nasrl/core/rng.hpp"
#include "nasrl/nn/activation.hpp"
#include "nasrl/nn/gemm.hpp"
#include "nasrl/nn/layer.hpp"

namespace nasrl::nn {

template <class Scalar, int In = Dynamic, int Out = Dynamic, class Act = Identity>
class Dense {
 public:
  using scalar_type = Scalar;
  using activation = Act;
  static constexpr int in_dim = In;
  static constexpr int out_dim = Out;
  using InputBatch = Batch<Scalar, In>;
  using OutputBatch = Batch<Scalar, Out>;

  Dense() requires(In != Dynamic && Out != Dynamic) : Dense(In, Out) {}

  Dense(Index inputs, Index outputs) {
    core::require(inputs > 0 && outputs > 0, "Dense: shape ", inputs, " -> ", outputs,
                  ", expected positive sizes");
    core::require((In == Dynamic || inputs == In) && (Out == Dynamic || outputs == Out),
                  "Dense: shape ", inputs, " -> ", outputs, " does not match the compile-time ", In,
                  " -> ", Out);
    weight.resize(outputs, inputs);
    bias.resize(outputs, 1);
  }

  [[nodiscard]] Index input_size() const { return weight.cols(); }
  [[nodiscard]] Index output_size() const { return weight.rows(); }

  // Orthogonal weights with gain, zero bias (the PPO convention).
  void init_orthogonal(core::Rng& rng, double gain) {
    core::init_orthogonal(weight.value, rng, gain);
    bias.value.setZero();
  }
  // PyTorch's default for Linear: both drawn from U(-1/sqrt(fan_in), 1/sqrt(fan_in)).
  void init_fan_in_uniform(core::Rng& rng) {
    core::init_fan_in_uniform(weight.value, rng, input_size());
    core::init_fan_in_uniform(bias.value, rng, input_size());
  }

  template <class Derived>
  const OutputBatch& forward(const Eigen::MatrixBase<Derived>& x) {
    require_rows(x, input_size(), "Dense::forward");
    select_slot(x.cols());
    slot().input = x;
    forward_input();
    return slot().output;
  }

  // Requires a preceding forward() with the same batch.
  template <class Derived>
  const InputBatch& backward(const Eigen::MatrixBase<Derived>& dy) {
    Workspace& w = slot();
    core::require(dy.rows() == output_size() && dy.cols() == w.output.cols(),
                  "Dense::backward: gradient is ", dy.rows(), "x", dy.cols(), ", expected ",
                  output_size(), "x", w.output.cols(), " (the shape of the last forward output)");
    w.pre_activation_grad = dy;
    propagate();
    return w.input_grad;
  }

  template <class F>
  void visit_params(F&& f) {
    f(weight);
    f(bias);
  }

  [[nodiscard]] const OutputBatch& output() const { return slots_[active_].output; }

  core::Param<Scalar> weight;
  core::Param<Scalar, Dynamic, 1> bias;

 private:
  struct Workspace {
    InputBatch input;
    OutputBatch output;
    OutputBatch pre_activation_grad;
    InputBatch input_grad;
  };

  Workspace& slot() { return slots_[active_]; }

  // The slot that last served `cols` columns, else the one not used last.
  void select_slot(Index cols) {
    if (slots_[active_].input.cols() == cols) return;
    active_ = 1 - active_;
  }

  // The work of forward() and backward() on the layer's own matrices: whatever expression types
  // callers pass, only the copy into the slot's input / pre_activation_grad is instantiated per
  // type.
  void forward_input() {
    Workspace& w = slot();
    w.output.resize(output_size(), w.input.cols());
    // The bias seeds the accumulating product: Eigen would zero the output before a GEMM anyway,
    // so the bias costs no extra pass over the output.
    w.output.colwise() = bias.value.col(0);
    add_product(w.output, weight.value, w.input);
    if constexpr (!std::is_same_v<Act, Identity>) w.output.array() = Act::apply(w.output.array());
  }

  // From dL/dY in the slot's pre_activation_grad: dL/d(pre-activation) there, the parameter
  // gradients and dL/dX in its input_grad.
  void propagate() {
    Workspace& w = slot();
    if constexpr (!std::is_same_v<Act, Identity>)
      w.pre_activation_grad.array() *= Act::derivative_from_output(w.output.array());
    const OutputBatch& dz = w.pre_activation_grad;
    const InputBatch& input = w.input;  // a const operand: the same product type as other layers'
    add_product_transposed_rhs(weight.grad, dz, input);
    bias.grad.col(0) += dz.rowwise().sum();
    w.input_grad.resize(input_size(), w.output.cols());
    set_product_transposed_lhs(w.input_grad, weight.value, dz);
  }

  std::array<Workspace, 2> slots_;
  int active_ = 0;
};

}  // namespace nasrl::nn
