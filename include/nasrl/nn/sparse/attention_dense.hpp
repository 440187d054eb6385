#pragma once
// Attention-gated dense layers (seed 003 §3.3.3): Y = act((A ⊙ W) X + b), where the attention
// matrix A = T(A_w) is a transform of a trainable matrix A_w of W's shape, applied per unit (one
// row of W holds one unit's input weights):
// - SoftmaxAttention: A_j = k * softmax(A_w,j / tau) over unit j's inputs; A_w starts at zero, so
//   every input starts with attention k / inputs; k is the expected number of inputs per unit.
// - RemoidAttention: A = rho(A_w), rho(x) = relu(a x) - relu(a x - 1) = clamp(a x, 0, 1), a cheap
//   sigmoid with slope a. A_w starts at 0.5 / a so that A starts at 0.5; the seed's 1 / a would
//   give rho = 1 (full attention), not the 0.5 it intends.
// AttentionDense is the dense layer (nn/dense.hpp) with AttentionWeightMap; SoftmaxAttentionDense
// and RemoidAttentionDense name the two layers.

#include <cmath>

#include "nasrl/nn/dense.hpp"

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

// W acts as A ⊙ W with A = T(A_w); A_w is the map's own parameter.
template <class Scalar, class Attention>
class AttentionWeightMap {
 public:
  static constexpr const char* layer_name = "AttentionDense";

  explicit AttentionWeightMap(Attention attention) : transform_(attention) {
    transform_.validate();
  }

  [[nodiscard]] const Attention& transform() const { return transform_; }
  [[nodiscard]] core::Param<Scalar>& logits() { return logits_; }
  [[nodiscard]] const core::Param<Scalar>& logits() const { return logits_; }
  [[nodiscard]] Matrix<Scalar> attention() const {
    Matrix<Scalar> result;
    transform_.apply(logits_.value, result);
    return result;
  }

  std::pair<Index, Index> resize(Index outputs, Index inputs) {
    logits_.resize(outputs, inputs);
    transform_.initial_logits(logits_.value);
    // Sized (and defined) here: a copy of a layer before its first forward reads them.
    attention_.setZero(outputs, inputs);
    effective_.setZero(outputs, inputs);
    effective_grad_.setZero(outputs, inputs);
    attention_grad_.setZero(outputs, inputs);
    return {outputs, inputs};
  }
  // Orthogonal W with gain, A_w at its initial value.
  void init_orthogonal(core::Param<Scalar>& weight, core::Rng& rng, double gain) {
    core::init_orthogonal(weight.value, rng, gain);
    transform_.initial_logits(logits_.value);
  }
  void prepare(const core::Param<Scalar>& weight) {
    transform_.apply(logits_.value, attention_);
    effective_.noalias() = attention_.cwiseProduct(weight.value);
  }
  template <class Out, class In>
  void add_product(const core::Param<Scalar>& /*weight*/, Out& out, const In& x) const {
    nn::add_product(out, effective_, x);
  }
  template <class Dz, class In, class Dx>
  void backward(core::Param<Scalar>& weight, const Dz& dz, const In& x, Dx& dx) {
    effective_grad_.noalias() = dz * x.transpose();
    weight.grad.array() += effective_grad_.array() * attention_.array();
    attention_grad_.noalias() = effective_grad_.cwiseProduct(weight.value);
    transform_.backward(logits_.value, attention_, attention_grad_, logits_.grad);
    set_product_transposed_lhs(dx, effective_, dz);
  }
  template <class F>
  void visit_params(F&& f) {
    f(logits_);
  }

 private:
  Attention transform_;
  core::Param<Scalar> logits_;  // A_w
  Matrix<Scalar> attention_;
  Matrix<Scalar> effective_;
  Matrix<Scalar> effective_grad_;
  Matrix<Scalar> attention_grad_;
};

template <class Scalar, int In, int Out, class Act, class Attention>
class AttentionDense : public Dense<Scalar, In, Out, Act, AttentionWeightMap<Scalar, Attention>> {
  using Map = AttentionWeightMap<Scalar, Attention>;
  using Base = Dense<Scalar, In, Out, Act, Map>;

 public:
  explicit AttentionDense(Attention attention = {}) requires(In != Dynamic && Out != Dynamic)
      : AttentionDense(In, Out, attention) {}
  AttentionDense(Index inputs, Index outputs, Attention attention = {})
      : Base(inputs, outputs, Map(attention)) {}

  [[nodiscard]] const Attention& attention_transform() const {
    return this->weight_map().transform();
  }
  // A_w, the trainable matrix the attention is computed from.
  [[nodiscard]] core::Param<Scalar>& attention_logits() {
    return this->mutable_weight_map().logits();
  }
  [[nodiscard]] const core::Param<Scalar>& attention_logits() const {
    return this->weight_map().logits();
  }
  // The attention matrix A for the current A_w.
  [[nodiscard]] Matrix<Scalar> attention() const { return this->weight_map().attention(); }
  // A ⊙ W, the weights the layer applies (for the sparsity metrics).
  [[nodiscard]] Matrix<Scalar> effective_weight() const {
    return attention().cwiseProduct(this->weight.value);
  }
};

template <class Scalar, int In = Dynamic, int Out = Dynamic, class Act = Identity>
using SoftmaxAttentionDense = AttentionDense<Scalar, In, Out, Act, SoftmaxAttention>;

template <class Scalar, int In = Dynamic, int Out = Dynamic, class Act = Identity>
using RemoidAttentionDense = AttentionDense<Scalar, In, Out, Act, RemoidAttention>;

}  // namespace nasrl::nn::sparse
