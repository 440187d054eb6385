#pragma once
// Sequential<Layers...>: layers composed at compile time; adjacent compile-time sizes are
// checked with static_assert, run-time sizes at construction.

#include <tuple>
#include <utility>

#include "nasrl/nn/layer.hpp"

namespace nasrl::nn {

template <Layer... Layers>
class Sequential {
  static_assert(sizeof...(Layers) >= 1, "Sequential needs at least one layer");
  using Tuple = std::tuple<Layers...>;
  static constexpr std::size_t count = sizeof...(Layers);

  template <std::size_t I>
  using At = std::tuple_element_t<I, Tuple>;

  static constexpr bool adjacent_sizes_match() {
    return []<std::size_t... I>(std::index_sequence<I...>) {
      return ((At<I>::out_dim == Dynamic || At<I + 1>::in_dim == Dynamic ||
               At<I>::out_dim == At<I + 1>::in_dim) &&
              ...);
    }
    (std::make_index_sequence<count - 1>{});
  }
  static_assert(adjacent_sizes_match(),
                "Sequential: a layer's out_dim differs from the next layer's in_dim");

 public:
  using scalar_type = typename At<0>::scalar_type;
  static constexpr int in_dim = At<0>::in_dim;
  static constexpr int out_dim = At<count - 1>::out_dim;

  Sequential() requires(std::is_default_constructible_v<Layers>&&...) = default;

  explicit Sequential(Layers... layers) : layers_(std::move(layers)...) {
    [&]<std::size_t... I>(std::index_sequence<I...>) {
      (core::require(std::get<I>(layers_).output_size() == std::get<I + 1>(layers_).input_size(),
                     "Sequential: layer ", I, " outputs ", std::get<I>(layers_).output_size(),
                     " but layer ", I + 1, " expects ", std::get<I + 1>(layers_).input_size()),
       ...);
    }
    (std::make_index_sequence<count - 1>{});
  }

  [[nodiscard]] Index input_size() const { return std::get<0>(layers_).input_size(); }
  [[nodiscard]] Index output_size() const { return std::get<count - 1>(layers_).output_size(); }

  template <class Derived>
  decltype(auto) forward(const Eigen::MatrixBase<Derived>& x) {
    return forward_from<0>(x);
  }

  template <class Derived>
  decltype(auto) backward(const Eigen::MatrixBase<Derived>& dy) {
    return backward_from<count - 1>(dy);
  }

  template <class F>
  void visit_params(F&& f) {
    std::apply([&](auto&... layer) { (layer.visit_params(f), ...); }, layers_);
  }

  template <std::size_t I>
  auto& layer() {
    return std::get<I>(layers_);
  }

 private:
  template <std::size_t I, class Derived>
  decltype(auto) forward_from(const Eigen::MatrixBase<Derived>& x) {
    const auto& y = std::get<I>(layers_).forward(x);
    if constexpr (I + 1 == count)
      return y;
    else
      return forward_from<I + 1>(y);
  }

  template <std::size_t I, class Derived>
  decltype(auto) backward_from(const Eigen::MatrixBase<Derived>& dy) {
    const auto& dx = std::get<I>(layers_).backward(dy);
    if constexpr (I == 0)
      return dx;
    else
      return backward_from<I - 1>(dx);
  }

  Tuple layers_;
};

}  // namespace nasrl::nn
