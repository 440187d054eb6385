#pragma once
// Element-wise activations. Each derivative is expressed through the activation's *output* y,
// so a layer only keeps its output for backward.

#include <string_view>

#include "nasrl/core/types.hpp"

namespace nasrl::nn {

struct Identity {
  static constexpr std::string_view name = "identity";
  template <class A>
  static auto apply(const A& x) {
    return x;
  }
  template <class A>
  static auto derivative_from_output(const A& y) {
    return y * 0 + 1;
  }
};

struct Relu {
  static constexpr std::string_view name = "relu";
  template <class A>
  static auto apply(const A& x) {
    return x.max(0);
  }
  template <class A>
  static auto derivative_from_output(const A& y) {
    using S = typename A::Scalar;
    return (y > S(0)).template cast<S>();
  }
};

struct Tanh {
  static constexpr std::string_view name = "tanh";
  template <class A>
  static auto apply(const A& x) {
    return x.tanh();
  }
  template <class A>
  static auto derivative_from_output(const A& y) {
    return 1 - y.square();
  }
};

// ELU with alpha = 1: x for x > 0, exp(x) - 1 otherwise; derivative y + 1 on the negative side.
struct Elu {
  static constexpr std::string_view name = "elu";
  template <class A>
  static auto apply(const A& x) {
    using S = typename A::Scalar;
    return (x > S(0)).select(x, x.exp() - S(1));
  }
  template <class A>
  static auto derivative_from_output(const A& y) {
    using S = typename A::Scalar;
    return (y > S(0)).select(y * 0 + 1, y + S(1));
  }
};

struct Sigmoid {
  static constexpr std::string_view name = "sigmoid";
  template <class A>
  static auto apply(const A& x) {
    using S = typename A::Scalar;
    return S(1) / (S(1) + (-x).exp());
  }
  template <class A>
  static auto derivative_from_output(const A& y) {
    return y * (1 - y);
  }
};

template <class A>
concept ActivationFunction = requires {
  A::name;
  &A::template apply<Eigen::ArrayXd>;
};

}  // namespace nasrl::nn
