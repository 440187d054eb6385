#pragma once
// Attention-gated dense layers (seed 003 §3.3.3): Y = act((A ⊙ W) X + b), where the attention
// matrix A = T(A_w) is a transform of a trainable matrix A_w of W's shape, applied per unit (one
// row of W holds one unit's input weights):
// - SoftmaxAttention: A_j = k * softmax(A_w,j / tau) over unit j's inputs; A_w starts at zero, so
//   every input starts with attention k / inputs; k is the expected number of inputs per unit.
// - RemoidAttention: A = rho(A_w), rho(x) = relu(a x) - relu(a x - 1) = clamp(a x, 0, 1), a cheap
//   sigmoid with slope a. A_w starts at 0.5 / a so that A starts at 0.5; the seed's 1 / a would
//   give rho = 1 (full attention), not the 0.5 it intends.
// SoftmaxAttentionDense and RemoidAttentionDense name the two layers.

#include <cmath>

#include "nasrl/core/init.hpp"
#include "nasrl/core/rng.hpp"
#include "nasrl/nn/activation.hpp"
#include "nasrl/nn/layer.hpp"

namespace nasrl::nn::sparse {

struct SoftmaxAttention {
  double expected_inputs = 1.0;  // k
  double temperature = 1.0;      // tau

  void validate() const {
    core::require(expected_inputs > 0 && std::isfinite(expected_inputs),
                  "SoftmaxAttention: expected_inputs (k) = ", expected_inputs,
                  ", expected a finite value > 0");
    core::require(temperature > 0 && std::isfinite(temperature),
                  "SoftmaxAttention: temperature = ", temperature, ", expected a finite value > 0");
  }
  template <class M>
  void initial_logits(M& logits) const {
    logits.setZero();
  }
  template <class M>
  void apply(const M& logits, M& attention) const {
    using S = typename M::Scalar;
    attention = (logits.array() / static_cast<S>(temperature)).matrix();
    for (Index j = 0; j < attention.rows(); ++j) {
      auto row = attention.row(j).array();
      row = (row - row.maxCoeff()).exp();  // shifted so that exp cannot overflow
      row *= static_cast<S>(expected_inputs) / row.sum();
    }
  }
  // dL/dA_w from dL/dA: with s = A / k, dL/dz_l = A_l (dA_l - sum_j dA_j s_j), z = A_w / tau.
  template <class M>
  void backward(const M& /*logits*/, const M& attention, const M& attention_grad,
                M& logits_grad) const {
    using S = typename M::Scalar;
    for (Index j = 0; j < attention.rows(); ++j) {
      const S weighted =
          attention.row(j).dot(attention_grad.row(j)) / static_cast<S>(expected_inputs);
      logits_grad.row(j).array() += attention.row(j).array() *
                                    (attention_grad.row(j).array() - weighted) /
                                    static_cast<S>(temperature);
    }
  }
};

struct RemoidAttention {
  double slope = 1.0;  // a

  void validate() const {
    core::require(slope > 0 && std::isfinite(slope), "RemoidAttention: slope = ", slope,
                  ", expected a finite value > 0");
  }
  template <class M>
  void initial_logits(M& logits) const {
    logits.setConstant(static_cast<typename M::Scalar>(0.5 / slope));
  }
  template <class M>
  void apply(const M& logits, M& attention) const {
    using S = typename M::Scalar;
    attention = (static_cast<S>(slope) * logits.array()).max(S(0)).min(S(1)).matrix();
  }
  // rho' = a inside the ramp, 0 where it is flat.
  template <class M>
  void backward(const M& logits, const M& /*attention*/, const M& attention_grad,
                M& logits_grad) const {
    using S = typename M::Scalar;
    const auto scaled = static_cast<S>(slope) * logits.array();
    logits_grad.array() += ((scaled > S(0)) && (scaled < S(1)))
                               .select(static_cast<S>(slope) * attention_grad.array(), S(0));
  }
};

template <class Scalar, int In, int Out, class Act, class Attention>
class AttentionDense {
 public:
  using scalar_type = Scalar;
  using activation = Act;
  static constexpr int in_dim = In;
  static constexpr int out_dim = Out;
  using InputBatch = Batch<Scalar, In>;
  using OutputBatch = Batch<Scalar, Out>;
  using WeightMatrix = Matrix<Scalar>;

  explicit AttentionDense(Attention attention = {}) requires(In != Dynamic && Out != Dynamic)
      : AttentionDense(In, Out, attention) {}

  AttentionDense(Index inputs, Index outputs, Attention attention = {})
      : attention_transform_(attention) {
    attention_transform_.validate();
    core::require(inputs > 0 && outputs > 0, "AttentionDense: shape ", inputs, " -> ", outputs,
                  ", expected positive sizes");
    core::require((In == Dynamic || inputs == In) && (Out == Dynamic || outputs == Out),
                  "AttentionDense: shape ", inputs, " -> ", outputs,
                  " does not match the compile-time ", In, " -> ", Out);
    weight.resize(outputs, inputs);
    attention_logits.resize(outputs, inputs);
    bias.resize(outputs, 1);
    attention_transform_.initial_logits(attention_logits.value);
    // Sized (and defined) here: a copy of a fixed-size layer before its first forward reads them.
    attention_.setZero(outputs, inputs);
    effective_.setZero(outputs, inputs);
    effective_grad_.setZero(outputs, inputs);
    attention_grad_.setZero(outputs, inputs);
  }

  [[nodiscard]] Index input_size() const { return weight.cols(); }
  [[nodiscard]] Index output_size() const { return weight.rows(); }
  [[nodiscard]] const Attention& attention_transform() const { return attention_transform_; }

  // The attention matrix A for the current A_w.
  [[nodiscard]] WeightMatrix attention() const {
    WeightMatrix result;
    attention_transform_.apply(attention_logits.value, result);
    return result;
  }
  // A ⊙ W, the weights the layer applies (for the sparsity metrics).
  [[nodiscard]] WeightMatrix effective_weight() const {
    return attention().cwiseProduct(weight.value);
  }

  // Orthogonal W with gain, A_w at its initial value, zero bias.
  void init_orthogonal(core::Rng& rng, double gain) {
    core::init_orthogonal(weight.value, rng, gain);
    attention_transform_.initial_logits(attention_logits.value);
    bias.value.setZero();
  }

  template <class Derived>
  const OutputBatch& forward(const Eigen::MatrixBase<Derived>& x) {
    require_rows(x, input_size(), "AttentionDense::forward");
    attention_transform_.apply(attention_logits.value, attention_);
    effective_.noalias() = attention_.cwiseProduct(weight.value);
    input_ = x;
    output_.resize(output_size(), x.cols());
    output_.colwise() = bias.value.col(0);
    output_.noalias() += effective_ * input_;
    if constexpr (!std::is_same_v<Act, Identity>) output_.array() = Act::apply(output_.array());
    return output_;
  }

  // Requires a preceding forward() with the same batch and parameters.
  template <class Derived>
  const InputBatch& backward(const Eigen::MatrixBase<Derived>& dy) {
    core::require(dy.rows() == output_size() && dy.cols() == output_.cols(),
                  "AttentionDense::backward: gradient is ", dy.rows(), "x", dy.cols(),
                  ", expected ", output_size(), "x", output_.cols(),
                  " (the shape of the last forward output)");
    pre_activation_grad_.resize(output_size(), output_.cols());
    if constexpr (!std::is_same_v<Act, Identity>)
      pre_activation_grad_.array() = dy.array() * Act::derivative_from_output(output_.array());
    else
      pre_activation_grad_ = dy;
    effective_grad_.noalias() = pre_activation_grad_ * input_.transpose();
    weight.grad.array() += effective_grad_.array() * attention_.array();
    attention_grad_.noalias() = effective_grad_.cwiseProduct(weight.value);
    attention_transform_.backward(attention_logits.value, attention_, attention_grad_,
                                  attention_logits.grad);
    bias.grad.col(0) += pre_activation_grad_.rowwise().sum();
    input_grad_.resize(input_size(), output_.cols());
    input_grad_.noalias() = effective_.transpose() * pre_activation_grad_;
    return input_grad_;
  }

  template <class F>
  void visit_params(F&& f) {
    f(weight);
    f(attention_logits);
    f(bias);
  }

  [[nodiscard]] const OutputBatch& output() const { return output_; }

  core::Param<Scalar> weight;
  core::Param<Scalar> attention_logits;  // A_w
  core::Param<Scalar, Dynamic, 1> bias;

 private:
  Attention attention_transform_;
  WeightMatrix attention_;
  WeightMatrix effective_;
  WeightMatrix effective_grad_;
  WeightMatrix attention_grad_;
  InputBatch input_;
  OutputBatch output_;
  OutputBatch pre_activation_grad_;
  InputBatch input_grad_;
};

template <class Scalar, int In = Dynamic, int Out = Dynamic, class Act = Identity>
using SoftmaxAttentionDense = AttentionDense<Scalar, In, Out, Act, SoftmaxAttention>;

template <class Scalar, int In = Dynamic, int Out = Dynamic, class Act = Identity>
using RemoidAttentionDense = AttentionDense<Scalar, In, Out, Act, RemoidAttention>;

}  // namespace nasrl::nn::sparse
