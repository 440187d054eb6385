#pragma once
// MixedOp: the continuous relaxation of one edge, y = Σ_o p_o · o(x) with p = softmax(α / τ)
// (seed 001 §2). α is a parameter like any other (visited by visit_params and, alone, by
// visit_arch_params), so one loss trains θ and α together.

#include <array>
#include <cmath>
#include <cstddef>
#include <tuple>
#include <utility>

#include "nasrl/nn/darts/op.hpp"

namespace nasrl::nn::darts {

template <class S, class Set>
class MixedOp;

template <class S, template <class> class... Ops>
class MixedOp<S, OpSet<Ops...>> {
 public:
  using scalar_type = S;
  using op_set = OpSet<Ops...>;
  static constexpr std::size_t num_ops = op_set::size;
  static constexpr int in_dim = Dynamic;
  static constexpr int out_dim = Dynamic;

  // α starts at zero (uniform op weights), as in DARTS up to its tiny random noise.
  explicit MixedOp(Index width, double temperature = 1.0)
      : ops_(Ops<S>(width)...), alpha(static_cast<Index>(num_ops), 1), width_(width) {
    set_temperature(temperature);
  }

  void init(core::Rng& rng) {
    std::apply([&](auto&... op) { (op.init(rng), ...); }, ops_);
  }

  void set_temperature(double temperature) {
    core::require(temperature > 0 && std::isfinite(temperature), "MixedOp: temperature ",
                  temperature, ", expected a positive finite value");
    temperature_ = temperature;
  }
  [[nodiscard]] double temperature() const { return temperature_; }

  [[nodiscard]] Index width() const { return width_; }
  [[nodiscard]] Index input_size() const { return width_; }
  [[nodiscard]] Index output_size() const { return width_; }

  // softmax(α / τ), the current op weights (entry o belongs to op_set::names[o]).
  [[nodiscard]] Vector<S> weights() const {
    Vector<S> result;
    compute_weights(result);
    return result;
  }

  template <class Derived>
  const Batch<S>& forward(const Eigen::MatrixBase<Derived>& x) {
    core::require(x.rows() == width_, "MixedOp::forward: input has ", x.rows(),
                  " rows, expected the width ", width_, " (one sample per column)");
    input_ = x;
    compute_weights(probabilities_);
    output_.setZero(width_, x.cols());
    for_each_op([&]<std::size_t I>(auto& op) {
      if constexpr (I != op_set::zero_index)  // Zero adds nothing and has no parameters
        output_.noalias() += probabilities_(I) * op.forward(input_);
    });
    return output_;
  }

  // dL/dp_o = <dy, o(x)>; through the softmax dL/dα_k = p_k (g_k − Σ_o p_o g_o) / τ.
  template <class Derived>
  const Batch<S>& backward(const Eigen::MatrixBase<Derived>& dy) {
    core::require(dy.rows() == width_ && dy.cols() == output_.cols(),
                  "MixedOp::backward: gradient is ", dy.rows(), "x", dy.cols(), ", expected ",
                  width_, "x", output_.cols(), " (the shape of the last forward output)");
    output_grad_ = dy;
    input_grad_.setZero(width_, dy.cols());
    std::array<S, num_ops> op_grads{};
    for_each_op([&]<std::size_t I>(auto& op) {
      if constexpr (I != op_set::zero_index) {
        op_grads[I] = (output_grad_.array() * op.output().array()).sum();
        scaled_grad_ = probabilities_(I) * output_grad_;
        input_grad_ += op.backward(scaled_grad_);
      }
    });
    S mean = 0;
    for (std::size_t o = 0; o < num_ops; ++o) mean += probabilities_(Index(o)) * op_grads[o];
    const S inverse_temperature = S(1) / static_cast<S>(temperature_);
    for (std::size_t o = 0; o < num_ops; ++o)
      alpha.grad(Index(o), 0) +=
          inverse_temperature * probabilities_(Index(o)) * (op_grads[o] - mean);
    return input_grad_;
  }

  [[nodiscard]] const Batch<S>& output() const { return output_; }

  template <class F>
  void visit_weight_params(F&& f) {
    std::apply([&](auto&... op) { (op.visit_params(f), ...); }, ops_);
  }
  template <class F>
  void visit_arch_params(F&& f) {
    f(alpha);
  }
  template <class F>
  void visit_params(F&& f) {
    visit_weight_params(f);
    visit_arch_params(f);
  }

  template <std::size_t I>
  [[nodiscard]] auto& op() {
    return std::get<I>(ops_);
  }
  template <std::size_t I>
  [[nodiscard]] const auto& op() const {
    return std::get<I>(ops_);
  }
  [[nodiscard]] const typename op_set::template Tuple<S>& ops() const { return ops_; }

 private:
  // Into a kept vector, so that forward() allocates nothing once warm.
  void compute_weights(Vector<S>& result) const {
    const S max_alpha = alpha.value.maxCoeff();
    result.resize(alpha.rows());
    result.array() =
        ((alpha.value.col(0).array() - max_alpha) / static_cast<S>(temperature_)).exp();
    result /= result.sum();
  }

  template <class F>
  void for_each_op(F&& f) {
    [&]<std::size_t... I>(std::index_sequence<I...>) {
      (f.template operator()<I>(std::get<I>(ops_)), ...);
    }
    (std::make_index_sequence<num_ops>{});
  }

  typename op_set::template Tuple<S> ops_;

 public:
  core::Param<S, Dynamic, 1> alpha;  // pre-softmax architecture variables, one per op

 private:
  Index width_;
  double temperature_ = 1.0;
  Vector<S> probabilities_;
  Batch<S> input_;
  Batch<S> output_;
  Batch<S> output_grad_;
  Batch<S> scaled_grad_;
  Batch<S> input_grad_;
};

}  // namespace nasrl::nn::darts
