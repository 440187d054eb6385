#pragma once
// Mlp<Scalar, Act, Widths...>: a compile-time MLP, e.g. Mlp<float, Tanh, 22, 64, 64, 1> is
// 22 -> 64 -> 64 -> 1 with tanh after each hidden layer and a linear output.

#include <array>
#include <tuple>
#include <utility>

#include "nasrl/nn/dense.hpp"
#include "nasrl/nn/layer.hpp"

namespace nasrl::nn {

namespace detail {
template <class Scalar, class Act, class Indices, int... Widths>
struct MlpLayers;

template <class Scalar, class Act, std::size_t... I, int... Widths>
struct MlpLayers<Scalar, Act, std::index_sequence<I...>, Widths...> {
  static constexpr std::array<int, sizeof...(Widths)> widths{Widths...};
  static constexpr std::size_t count = sizeof...(I);
  // Layers with run-time sizes: every Mlp and DynamicMlp of one scalar type and activation
  // shares one instantiation of the layer code, whatever its widths.
  using type = std::tuple<
      Dense<Scalar, Dynamic, Dynamic, std::conditional_t<I + 1 == count, Identity, Act>>...>;
  static type make() { return type(std::tuple_element_t<I, type>(widths[I], widths[I + 1])...); }
};
}  // namespace detail

template <class Scalar, class Act, int... Widths>
class Mlp {
  static_assert(sizeof...(Widths) >= 2, "Mlp needs at least an input and an output width");
  static_assert(((Widths > 0) && ...), "Mlp widths must be positive compile-time sizes");
  using LayerList =
      detail::MlpLayers<Scalar, Act, std::make_index_sequence<sizeof...(Widths) - 1>, Widths...>;
  using Layers = typename LayerList::type;

 public:
  using scalar_type = Scalar;
  static constexpr std::array<int, sizeof...(Widths)> widths{Widths...};
  static constexpr int in_dim = widths.front();
  static constexpr int out_dim = widths.back();
  static constexpr std::size_t num_layers = sizeof...(Widths) - 1;

  [[nodiscard]] static constexpr Index input_size() { return in_dim; }
  [[nodiscard]] static constexpr Index output_size() { return out_dim; }

  // Orthogonal init: hidden layers with `hidden_gain`, the output layer with `output_gain`.
  void init_orthogonal(core::Rng& rng, double hidden_gain, double output_gain) {
    for_each_layer([&](auto& layer, std::size_t index) {
      layer.init_orthogonal(rng, index + 1 == num_layers ? output_gain : hidden_gain);
    });
  }
  void init_fan_in_uniform(core::Rng& rng) {
    for_each_layer([&](auto& layer, std::size_t) { layer.init_fan_in_uniform(rng); });
  }

  template <class Derived>
  const Batch<Scalar, out_dim>& forward(const Eigen::MatrixBase<Derived>& x) {
    return forward_from<0>(x);
  }

  template <class Derived>
  const Batch<Scalar, in_dim>& backward(const Eigen::MatrixBase<Derived>& dy) {
    return backward_from<num_layers - 1>(dy);
  }

  // backward() without the first layer's dL/dX: the same parameter gradients.
  template <class Derived>
  void backward_params(const Eigen::MatrixBase<Derived>& dy) {
    backward_params_from<num_layers - 1>(dy);
  }

  template <class F>
  void visit_params(F&& f) {
    for_each_layer([&](auto& layer, std::size_t) { layer.visit_params(f); });
  }

  template <std::size_t I>
  auto& layer() {
    return std::get<I>(layers_);
  }

 private:
  template <std::size_t I, class Derived>
  const Batch<Scalar, out_dim>& forward_from(const Eigen::MatrixBase<Derived>& x) {
    const auto& y = std::get<I>(layers_).forward(x);
    if constexpr (I + 1 == num_layers)
      return y;
    else
      return forward_from<I + 1>(y);
  }

  template <std::size_t I, class Derived>
  const Batch<Scalar, in_dim>& backward_from(const Eigen::MatrixBase<Derived>& dy) {
    const auto& dx = std::get<I>(layers_).backward(dy);
    if constexpr (I == 0)
      return dx;
    else
      return backward_from<I - 1>(dx);
  }

  template <std::size_t I, class Derived>
  void backward_params_from(const Eigen::MatrixBase<Derived>& dy) {
    if constexpr (I == 0)
      nn::backward_params(std::get<0>(layers_), dy);
    else
      backward_params_from<I - 1>(std::get<I>(layers_).backward(dy));
  }

  template <class F>
  void for_each_layer(F&& f) {
    [&]<std::size_t... I>(std::index_sequence<I...>) {
      (f(std::get<I>(layers_), I), ...);
    }
    (std::make_index_sequence<num_layers>{});
  }

  Layers layers_ = LayerList::make();
};

}  // namespace nasrl::nn
