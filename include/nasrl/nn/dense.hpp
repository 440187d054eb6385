#pragma once
// Dense: Y = act(W X + b), the one dense layer of nasrl. In/Out are compile-time sizes or Dynamic
// (sizes given at construction). The activation is fused so that one pass over the output serves
// both. What W is and how it acts on a batch is the WeightMap's: PlainWeightMap (W itself, here),
// the sparse layers' masked, attention-gated and gathered (CSR) maps (nn/sparse/); the skeleton —
// workspaces, bias, activation, the gradient checks — is written once, here.
// The workspaces come in two slots, each kept for the batch width it last served: a trainer that
// alternates between two widths (acting on the environments, updating on minibatches) reuses both
// instead of reallocating at every switch.
//
// A WeightMap provides (S the scalar, `weight` the layer's Param<S>):
// clang-format off
//   static constexpr const char* layer_name;          in error messages
//   std::pair<Index, Index> resize(outputs, inputs)    sizes its own state; the Param's shape
//   void init_orthogonal(weight, rng, gain)
//   void prepare(const weight&)                        before each forward: derived weights
//   void add_product(const weight&, out, x)            out += W_eff x
//   void backward(weight&, dz, x, dx)                  accumulates dW (and its own), dx = W_effᵀ dz
//   void backward_weights(weight&, dz, x)              optional: backward without dx
//   void visit_params(f)                               its own parameters (between W and b)
// clang-format on

#include <array>
#include <utility>

#include "nasrl/core/init.hpp"
#include "nasrl/core/rng.hpp"
#include "nasrl/nn/activation.hpp"
#include "nasrl/nn/gemm.hpp"
#include "nasrl/nn/layer.hpp"

namespace nasrl::nn {

// W acts as itself, through the GEMMs of gemm.hpp.
struct PlainWeightMap {
  static constexpr const char* layer_name = "Dense";
  [[nodiscard]] std::pair<Index, Index> resize(Index outputs, Index inputs) const {
    return {outputs, inputs};
  }
  template <class S>
  void init_orthogonal(core::Param<S>& weight, core::Rng& rng, double gain) const {
    core::init_orthogonal(weight.value, rng, gain);
  }
  template <class S>
  void prepare(const core::Param<S>& /*weight*/) const {}
  template <class S, class Out, class In>
  void add_product(const core::Param<S>& weight, Out& out, const In& x) const {
    nn::add_product(out, weight.value, x);
  }
  template <class S, class Dz, class In, class Dx>
  void backward(core::Param<S>& weight, const Dz& dz, const In& x, Dx& dx) const {
    add_product_transposed_rhs(weight.grad, dz, x);
    set_product_transposed_lhs(dx, weight.value, dz);
  }
  template <class S, class Dz, class In>
  void backward_weights(core::Param<S>& weight, const Dz& dz, const In& x) const {
    add_product_transposed_rhs(weight.grad, dz, x);
  }
  template <class F>
  void visit_params(F&& /*f*/) {}
};

template <class Scalar, int In = Dynamic, int Out = Dynamic, class Act = Identity,
          class WeightMap = PlainWeightMap>
class Dense {
 public:
  using scalar_type = Scalar;
  using activation = Act;
  using weight_map_type = WeightMap;
  static constexpr int in_dim = In;
  static constexpr int out_dim = Out;
  using InputBatch = Batch<Scalar, In>;
  using OutputBatch = Batch<Scalar, Out>;

  Dense() requires(In != Dynamic && Out != Dynamic) : Dense(In, Out) {}

  Dense(Index inputs, Index outputs, WeightMap map = {})
      : map_(std::move(map)), inputs_(inputs), outputs_(outputs) {
    core::require(inputs > 0 && outputs > 0, WeightMap::layer_name, ": shape ", inputs, " -> ",
                  outputs, ", expected positive sizes");
    core::require((In == Dynamic || inputs == In) && (Out == Dynamic || outputs == Out),
                  WeightMap::layer_name, ": shape ", inputs, " -> ", outputs,
                  " does not match the compile-time ", In, " -> ", Out);
    const auto [rows, cols] = map_.resize(outputs, inputs);
    weight.resize(rows, cols);
    bias.resize(outputs, 1);
  }

  [[nodiscard]] Index input_size() const { return inputs_; }
  [[nodiscard]] Index output_size() const { return outputs_; }

  // Orthogonal weights with gain (as the map stores them), zero bias (the PPO convention).
  void init_orthogonal(core::Rng& rng, double gain) {
    map_.init_orthogonal(weight, rng, gain);
    bias.value.setZero();
  }
  // PyTorch's default for Linear: both drawn from U(-1/sqrt(fan_in), 1/sqrt(fan_in)).
  void init_fan_in_uniform(core::Rng& rng) requires std::is_same_v<WeightMap, PlainWeightMap> {
    core::init_fan_in_uniform(weight.value, rng, input_size());
    core::init_fan_in_uniform(bias.value, rng, input_size());
  }

  template <class Derived>
  const OutputBatch& forward(const Eigen::MatrixBase<Derived>& x) {
    core::require(x.rows() == input_size(), WeightMap::layer_name, "::forward: input has ",
                  x.rows(), " rows, expected ", input_size(), " (one sample per column)");
    select_slot(x.cols());
    slot().input = x;
    forward_input();
    return slot().output;
  }

  // Requires a preceding forward() with the same batch and parameters.
  template <class Derived>
  const InputBatch& backward(const Eigen::MatrixBase<Derived>& dy) {
    propagate(take_gradient(dy, "::backward"), true);
    return slot().input_grad;
  }

  // backward() without dL/dX (the slot's input gradient is then stale): the same parameter
  // gradients, for a first layer whose inputs are data. Weight maps without backward_weights
  // compute dL/dX anyway.
  template <class Derived>
  void backward_params(const Eigen::MatrixBase<Derived>& dy) {
    propagate(take_gradient(dy, "::backward_params"), false);
  }

  template <class F>
  void visit_params(F&& f) {
    f(weight);
    map_.visit_params(f);
    f(bias);
  }

  [[nodiscard]] const OutputBatch& output() const { return slots_[active_].output; }
  [[nodiscard]] const WeightMap& weight_map() const { return map_; }

  core::Param<Scalar> weight;
  core::Param<Scalar, Dynamic, 1> bias;

 protected:
  WeightMap& mutable_weight_map() { return map_; }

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
    map_.prepare(weight);
    map_.add_product(weight, w.output, w.input);
    if constexpr (!std::is_same_v<Act, Identity>) w.output.array() = Act::apply(w.output.array());
  }

  // dL/dY into the slot's pre_activation_grad, checked against the last forward's shape.
  template <class Derived>
  Workspace& take_gradient(const Eigen::MatrixBase<Derived>& dy, const char* where) {
    Workspace& w = slot();
    core::require(dy.rows() == output_size() && dy.cols() == w.output.cols(), WeightMap::layer_name,
                  where, ": gradient is ", dy.rows(), "x", dy.cols(), ", expected ", output_size(),
                  "x", w.output.cols(), " (the shape of the last forward output)");
    w.pre_activation_grad = dy;
    return w;
  }

  // From dL/dY in w.pre_activation_grad: dL/d(pre-activation) there, the parameter gradients and,
  // with input_grad, dL/dX in w.input_grad.
  void propagate(Workspace& w, bool input_grad) {
    if constexpr (!std::is_same_v<Act, Identity>)
      w.pre_activation_grad.array() *= Act::derivative_from_output(w.output.array());
    const OutputBatch& dz = w.pre_activation_grad;
    const InputBatch& input = w.input;  // a const operand: the same product type as other layers'
    constexpr bool weights_alone = requires {
      map_.backward_weights(weight, dz, input);
    };
    if constexpr (weights_alone) {
      if (!input_grad) {
        map_.backward_weights(weight, dz, input);
        bias.grad.col(0) += dz.rowwise().sum();
        return;
      }
    }
    w.input_grad.resize(input_size(), w.output.cols());
    map_.backward(weight, dz, input, w.input_grad);
    bias.grad.col(0) += dz.rowwise().sum();
  }

  WeightMap map_;
  Index inputs_;
  Index outputs_;
  std::array<Workspace, 2> slots_;
  int active_ = 0;
};

}  // namespace nasrl::nn
