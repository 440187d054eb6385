#pragma once
// L1Penalized<Model>: a policy (any nn::Layer) whose chosen weight matrices carry the L1 penalty
// lambda * sum |w| of seed 003 §3.3.1, for trainers that only know the policy's own loss (as
// rl::Trainer): backward() runs the model's backward and then adds lambda * sign(w) to the
// gradients of the chosen parameters. The penalty's gradient is therefore added once per
// backward call — once per minibatch in PPO — whatever the batch size, i.e. the objective is
// (minibatch loss) + lambda * sum |w|, not a per-sample penalty.
//
// The chosen parameters are named by a selector: LayerWeights{{0, 1}} picks model.weight(0)
// and model.weight(1) (the hidden layers of an nn::DynamicMlp); any callable
// selector(model, f) that calls f(param) for each penalised Param works.

#include <cmath>
#include <cstddef>
#include <type_traits>
#include <utility>
#include <vector>

#include "nasrl/core/error.hpp"
#include "nasrl/nn/layer.hpp"
#include "nasrl/nn/sparse/regularisation.hpp"

namespace nasrl::nn::sparse {

// Selects model.weight(i) for each listed layer index i.
struct LayerWeights {
  std::vector<std::size_t> layers;

  template <class Model, class F>
  void operator()(Model& model, F&& f) const {
    for (const std::size_t i : layers) f(model.weight(i));
  }
};

template <Layer Model, class Selector = LayerWeights>
class L1Penalized {
 public:
  using scalar_type = typename Model::scalar_type;
  static constexpr int in_dim = Model::in_dim;
  static constexpr int out_dim = Model::out_dim;
  using ModelType = Model;

  L1Penalized(Model model, double lambda, Selector selector = {})
      : model_(std::move(model)), lambda_(lambda), selector_(std::move(selector)) {
    core::require(lambda >= 0 && std::isfinite(lambda), "L1Penalized: lambda = ", lambda,
                  ", expected a finite value >= 0");
  }

  [[nodiscard]] Index input_size() const { return model_.input_size(); }
  [[nodiscard]] Index output_size() const { return model_.output_size(); }
  [[nodiscard]] double lambda() const { return lambda_; }
  Model& model() { return model_; }
  const Model& model() const { return model_; }

  // For tables and evaluate_all when the model has them.
  [[nodiscard]] auto hidden_widths() const requires requires(const Model& m) { m.hidden_widths(); }
  { return model_.hidden_widths(); }

  // lambda * sum |w| over the chosen parameters at their current values.
  [[nodiscard]] double penalty() {
    double sum = 0;
    selector_(model_,
              [&](auto& param) { sum += static_cast<double>(param.value.array().abs().sum()); });
    return lambda_ * sum;
  }

  template <class Derived>
  decltype(auto) forward(const Eigen::MatrixBase<Derived>& x) {
    return model_.forward(x);
  }

  // The model's backward, then d(lambda * sum |w|)/dw = lambda * sign(w) (0 at w = 0) added once.
  template <class Derived>
  decltype(auto) backward(const Eigen::MatrixBase<Derived>& dy) {
    decltype(auto) dx = model_.backward(dy);
    if (lambda_ > 0) selector_(model_, [&](auto& param) { add_l1_gradient(param, lambda_); });
    return dx;
  }

  template <class F>
  void visit_params(F&& f) {
    model_.visit_params(f);
  }

 private:
  Model model_;
  double lambda_;
  Selector selector_;
};

}  // namespace nasrl::nn::sparse
