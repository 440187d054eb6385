#pragma once
// Dense: Y = act(W X + b). In/Out are compile-time sizes or Dynamic (sizes given at
// construction). The activation is fused so that one pass over the output serves both.

#include "nasrl/core/init.hpp"
#include "nasrl/core/rng.hpp"
#include "nasrl/nn/activation.hpp"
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
    input_ = x;
    forward_input();
    return output_;
  }

  // Requires a preceding forward() with the same batch.
  template <class Derived>
  const InputBatch& backward(const Eigen::MatrixBase<Derived>& dy) {
    core::require(dy.rows() == output_size() && dy.cols() == output_.cols(),
                  "Dense::backward: gradient is ", dy.rows(), "x", dy.cols(), ", expected ",
                  output_size(), "x", output_.cols(), " (the shape of the last forward output)");
    pre_activation_grad_ = dy;
    propagate();
    return input_grad_;
  }

  template <class F>
  void visit_params(F&& f) {
    f(weight);
    f(bias);
  }

  [[nodiscard]] const OutputBatch& output() const { return output_; }

  core::Param<Scalar> weight;
  core::Param<Scalar, Dynamic, 1> bias;

 private:
  // The work of forward() and backward() on the layer's own matrices: whatever expression types
  // callers pass, only the copy into input_ / pre_activation_grad_ is instantiated per type.
  void forward_input() {
    output_.resize(output_size(), input_.cols());
    // The bias seeds the accumulating product: Eigen would zero the output before a GEMM anyway,
    // so the bias costs no extra pass over the output.
    output_.colwise() = bias.value.col(0);
    output_.noalias() += weight.value * input_;
    if constexpr (!std::is_same_v<Act, Identity>) output_.array() = Act::apply(output_.array());
  }

  // From dL/dY in pre_activation_grad_: dL/d(pre-activation) there, the parameter gradients and
  // dL/dX in input_grad_.
  void propagate() {
    if constexpr (!std::is_same_v<Act, Identity>)
      pre_activation_grad_.array() *= Act::derivative_from_output(output_.array());
    const OutputBatch& dz = pre_activation_grad_;
    const InputBatch& input = input_;  // a const operand: the same product type as other layers'
    weight.grad.noalias() += dz * input.transpose();
    bias.grad.col(0) += dz.rowwise().sum();
    input_grad_.resize(input_size(), output_.cols());
    input_grad_.noalias() = weight.value.transpose() * dz;
  }

  InputBatch input_;
  OutputBatch output_;
  OutputBatch pre_activation_grad_;
  InputBatch input_grad_;
};

}  // namespace nasrl::nn
