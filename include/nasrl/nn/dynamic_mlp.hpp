#pragma once
// DynamicMlp: an MLP whose widths are chosen at run time (a sampled architecture), e.g.
// DynamicMlp<float, Relu>(18, {128, 32}, 4) is 18 -> 128 -> 32 -> 4, activation after each
// hidden layer, linear output. The GHN writes estimated weights into its parameters and reads
// the weight gradients back after backward().

#include <string>
#include <vector>

#include "nasrl/nn/dense.hpp"

namespace nasrl::nn {

template <class Scalar, class Act = Relu>
class DynamicMlp {
 public:
  using scalar_type = Scalar;
  static constexpr int in_dim = Dynamic;
  static constexpr int out_dim = Dynamic;
  using HiddenLayer = Dense<Scalar, Dynamic, Dynamic, Act>;
  using OutputLayer = Dense<Scalar, Dynamic, Dynamic, Identity>;

  DynamicMlp(Index inputs, const std::vector<Index>& hidden, Index outputs)
      : output_layer_(validated_last_width(inputs, hidden, outputs), outputs) {
    hidden_layers_.reserve(hidden.size());
    Index fan_in = inputs;
    for (Index width : hidden) {
      hidden_layers_.emplace_back(fan_in, width);
      fan_in = width;
    }
  }

  [[nodiscard]] Index input_size() const {
    return hidden_layers_.empty() ? output_layer_.input_size() : hidden_layers_[0].input_size();
  }
  [[nodiscard]] Index output_size() const { return output_layer_.output_size(); }
  [[nodiscard]] std::size_t num_layers() const { return hidden_layers_.size() + 1; }

  [[nodiscard]] std::vector<Index> hidden_widths() const {
    std::vector<Index> widths;
    for (const auto& layer : hidden_layers_) widths.push_back(layer.output_size());
    return widths;
  }

  // Layer i (0-based; the last one is the output layer) as (weight, bias) parameters.
  auto& weight(std::size_t i) {
    return i < hidden_layers_.size() ? hidden_layers_[i].weight : output_layer_.weight;
  }
  auto& bias(std::size_t i) {
    return i < hidden_layers_.size() ? hidden_layers_[i].bias : output_layer_.bias;
  }
  const auto& weight(std::size_t i) const {
    return i < hidden_layers_.size() ? hidden_layers_[i].weight : output_layer_.weight;
  }
  const auto& bias(std::size_t i) const {
    return i < hidden_layers_.size() ? hidden_layers_[i].bias : output_layer_.bias;
  }

  void init_orthogonal(core::Rng& rng, double hidden_gain, double output_gain) {
    for (auto& layer : hidden_layers_) layer.init_orthogonal(rng, hidden_gain);
    output_layer_.init_orthogonal(rng, output_gain);
  }
  void init_fan_in_uniform(core::Rng& rng) {
    for (auto& layer : hidden_layers_) layer.init_fan_in_uniform(rng);
    output_layer_.init_fan_in_uniform(rng);
  }

  template <class Derived>
  const Batch<Scalar>& forward(const Eigen::MatrixBase<Derived>& x) {
    require_rows(x, input_size(), "DynamicMlp::forward");
    if (hidden_layers_.empty()) return output_layer_.forward(x);
    const Batch<Scalar>* h = &hidden_layers_[0].forward(x);
    for (std::size_t i = 1; i < hidden_layers_.size(); ++i) h = &hidden_layers_[i].forward(*h);
    return output_layer_.forward(*h);
  }

  template <class Derived>
  const Batch<Scalar>& backward(const Eigen::MatrixBase<Derived>& dy) {
    const Batch<Scalar>* g = &output_layer_.backward(dy);
    for (std::size_t i = hidden_layers_.size(); i-- > 0;) g = &hidden_layers_[i].backward(*g);
    return *g;
  }

  // backward() without the first layer's dL/dX: the same parameter gradients.
  template <class Derived>
  void backward_params(const Eigen::MatrixBase<Derived>& dy) {
    if (hidden_layers_.empty()) {
      output_layer_.backward_params(dy);
      return;
    }
    const Batch<Scalar>* g = &output_layer_.backward(dy);
    for (std::size_t i = hidden_layers_.size() - 1; i > 0; --i) g = &hidden_layers_[i].backward(*g);
    hidden_layers_[0].backward_params(*g);
  }

  template <class F>
  void visit_params(F&& f) {
    for (auto& layer : hidden_layers_) layer.visit_params(f);
    output_layer_.visit_params(f);
  }

 private:
  static Index validated_last_width(Index inputs, const std::vector<Index>& hidden, Index outputs) {
    core::require(inputs > 0 && outputs > 0, "DynamicMlp: input size ", inputs, " and output size ",
                  outputs, ", expected both positive");
    for (std::size_t i = 0; i < hidden.size(); ++i)
      core::require(hidden[i] > 0, "DynamicMlp: hidden width #", i, " is ", hidden[i],
                    ", expected a positive width");
    return hidden.empty() ? inputs : hidden.back();
  }

  std::vector<HiddenLayer> hidden_layers_;
  OutputLayer output_layer_;
};

}  // namespace nasrl::nn
