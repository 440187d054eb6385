#pragma once
// DARTS ops on feature vectors (docs/design.md §7, seed 001 §2): each op maps a width-D batch
// (D x B, one sample per column) to a width-D batch. An op is a class template over the scalar
// type that satisfies `Op`; an op set is a compile-time list of such templates and must contain
// ZeroOp and SkipOp. A user-defined op drops into a cell by satisfying the same concept.

#include <array>
#include <concepts>
#include <cstddef>
#include <string_view>
#include <tuple>
#include <type_traits>
#include <variant>

#include "nasrl/core/error.hpp"
#include "nasrl/core/param.hpp"
#include "nasrl/core/rng.hpp"
#include "nasrl/core/types.hpp"
#include "nasrl/nn/activation.hpp"
#include "nasrl/nn/dense.hpp"

namespace nasrl::nn::darts {

// forward(x) keeps its result (also readable as output()) in a workspace of the op; backward(dy)
// needs a preceding forward, accumulates parameter gradients and returns dL/dx.
template <class O>
concept Op = requires(O& op, const O& const_op, const Batch<typename O::scalar_type>& x,
                      core::Rng& rng, Index width) {
  typename O::scalar_type;
  { O::name } -> std::convertible_to<std::string_view>;
  O(width);
  { op.forward(x) } -> std::same_as<const Batch<typename O::scalar_type>&>;
  { op.backward(x) } -> std::same_as<const Batch<typename O::scalar_type>&>;
  { const_op.output() } -> std::same_as<const Batch<typename O::scalar_type>&>;
  { const_op.width() } -> std::convertible_to<Index>;
  op.init(rng);
  op.visit_params([](auto&) {});
};

namespace detail {
inline void require_width(Index width, std::string_view op) {
  core::require(width > 0, op, ": width ", width, ", expected a positive feature width");
}
inline void require_input(Index rows, Index width, std::string_view op) {
  core::require(rows == width, op, "::forward: input has ", rows, " rows, expected the width ",
                width, " (one sample per column)");
}
template <class S>
void require_gradient(const Batch<S>& dy, const Batch<S>& output, std::string_view op) {
  core::require(dy.rows() == output.rows() && dy.cols() == output.cols(), op,
                "::backward: gradient is ", dy.rows(), "x", dy.cols(), ", expected ", output.rows(),
                "x", output.cols(), " (the shape of the last forward output)");
}
}  // namespace detail

// Outputs zeros: lets the search switch an edge off.
template <class S>
class ZeroOp {
 public:
  using scalar_type = S;
  static constexpr std::string_view name = "zero";
  explicit ZeroOp(Index width) : width_(width) { detail::require_width(width, name); }
  [[nodiscard]] Index width() const { return width_; }
  void init(core::Rng&) {}
  const Batch<S>& forward(const Batch<S>& x) {
    detail::require_input(x.rows(), width_, name);
    output_.setZero(width_, x.cols());
    return output_;
  }
  const Batch<S>& backward(const Batch<S>& dy) {
    detail::require_gradient(dy, output_, name);
    input_grad_.setZero(width_, dy.cols());
    return input_grad_;
  }
  [[nodiscard]] const Batch<S>& output() const { return output_; }
  template <class F>
  void visit_params(F&&) {}

 private:
  Index width_;
  Batch<S> output_;
  Batch<S> input_grad_;
};

// Identity (the skip connection).
template <class S>
class SkipOp {
 public:
  using scalar_type = S;
  static constexpr std::string_view name = "skip";
  explicit SkipOp(Index width) : width_(width) { detail::require_width(width, name); }
  [[nodiscard]] Index width() const { return width_; }
  void init(core::Rng&) {}
  const Batch<S>& forward(const Batch<S>& x) {
    detail::require_input(x.rows(), width_, name);
    output_ = x;
    return output_;
  }
  const Batch<S>& backward(const Batch<S>& dy) {
    detail::require_gradient(dy, output_, name);
    input_grad_ = dy;
    return input_grad_;
  }
  [[nodiscard]] const Batch<S>& output() const { return output_; }
  template <class F>
  void visit_params(F&&) {}

 private:
  Index width_;
  Batch<S> output_;
  Batch<S> input_grad_;
};

namespace detail {
// A width -> width nn::Dense with a fused activation; Name is supplied by the public op.
template <class S, class Act, class Derived>
class DenseOpBase {
 public:
  using scalar_type = S;
  explicit DenseOpBase(Index width) : dense_((require_width(width, Derived::name), width), width) {}
  [[nodiscard]] Index width() const { return dense_.output_size(); }
  // Orthogonal weights with gain 1 and zero bias, so that the op roughly preserves the scale.
  void init(core::Rng& rng) { dense_.init_orthogonal(rng, 1.0); }
  const Batch<S>& forward(const Batch<S>& x) {
    require_input(x.rows(), width(), Derived::name);
    return dense_.forward(x);
  }
  const Batch<S>& backward(const Batch<S>& dy) {
    require_gradient(dy, dense_.output(), Derived::name);
    return dense_.backward(dy);
  }
  [[nodiscard]] const Batch<S>& output() const { return dense_.output(); }
  template <class F>
  void visit_params(F&& f) {
    dense_.visit_params(f);
  }
  [[nodiscard]] nn::Dense<S, Dynamic, Dynamic, Act>& layer() { return dense_; }

 private:
  nn::Dense<S, Dynamic, Dynamic, Act> dense_;
};

// A parameter-free element-wise activation.
template <class S, class Act, class Derived>
class ActivationOpBase {
 public:
  using scalar_type = S;
  explicit ActivationOpBase(Index width) : width_(width) { require_width(width, Derived::name); }
  [[nodiscard]] Index width() const { return width_; }
  void init(core::Rng&) {}
  const Batch<S>& forward(const Batch<S>& x) {
    require_input(x.rows(), width_, Derived::name);
    output_.resize(width_, x.cols());
    output_.array() = Act::apply(x.array());
    return output_;
  }
  const Batch<S>& backward(const Batch<S>& dy) {
    require_gradient(dy, output_, Derived::name);
    input_grad_.resize(width_, dy.cols());
    input_grad_.array() = dy.array() * Act::derivative_from_output(output_.array());
    return input_grad_;
  }
  [[nodiscard]] const Batch<S>& output() const { return output_; }
  template <class F>
  void visit_params(F&&) {}

 private:
  Index width_;
  Batch<S> output_;
  Batch<S> input_grad_;
};
}  // namespace detail

template <class S>
class DenseOp : public detail::DenseOpBase<S, nn::Identity, DenseOp<S>> {
 public:
  static constexpr std::string_view name = "dense";
  using detail::DenseOpBase<S, nn::Identity, DenseOp<S>>::DenseOpBase;
};

template <class S>
class DenseReluOp : public detail::DenseOpBase<S, nn::Relu, DenseReluOp<S>> {
 public:
  static constexpr std::string_view name = "dense_relu";
  using detail::DenseOpBase<S, nn::Relu, DenseReluOp<S>>::DenseOpBase;
};

template <class S>
class DenseTanhOp : public detail::DenseOpBase<S, nn::Tanh, DenseTanhOp<S>> {
 public:
  static constexpr std::string_view name = "dense_tanh";
  using detail::DenseOpBase<S, nn::Tanh, DenseTanhOp<S>>::DenseOpBase;
};

template <class S>
class ReluOp : public detail::ActivationOpBase<S, nn::Relu, ReluOp<S>> {
 public:
  static constexpr std::string_view name = "relu";
  using detail::ActivationOpBase<S, nn::Relu, ReluOp<S>>::ActivationOpBase;
};

template <class S>
class TanhOp : public detail::ActivationOpBase<S, nn::Tanh, TanhOp<S>> {
 public:
  static constexpr std::string_view name = "tanh";
  using detail::ActivationOpBase<S, nn::Tanh, TanhOp<S>>::ActivationOpBase;
};

namespace detail {
// Two op templates are the same op when they make the same type: an alias template (the names
// before 0.2.0 below) is another template to clang, but the same op.
template <template <class> class A, template <class> class B>
inline constexpr bool same_op = std::is_same_v<A<double>, B<double>>;
}  // namespace detail

// A compile-time list of op templates, in the order of the α entries of every edge.
template <template <class> class... Ops>
struct OpSet {
  static constexpr std::size_t size = sizeof...(Ops);

  template <template <class> class O>
  static constexpr bool contains = (detail::same_op<O, Ops> || ...);

  static_assert(contains<ZeroOp> && contains<SkipOp>,
                "OpSet: every op set must contain ZeroOp and SkipOp (seed 001 §2)");
  static_assert((Op<Ops<double>> && ...), "OpSet: every entry must satisfy nasrl::nn::darts::Op");

  // Position of O in the list.
  template <template <class> class O>
  static constexpr std::size_t index_of = [] {
    std::size_t index = 0;
    const bool found = ((detail::same_op<O, Ops> ? true : (++index, false)) || ...);
    return found ? index : size;
  }();

  static constexpr std::size_t zero_index = index_of<ZeroOp>;

  static constexpr std::array<std::string_view, size> names{Ops<double>::name...};

  template <class S>
  using Tuple = std::tuple<Ops<S>...>;
  template <class S>
  using Variant = std::variant<Ops<S>...>;
};

// The default dense op set of docs/design.md §7.
using DefaultOpSet = OpSet<ZeroOp, SkipOp, DenseReluOp, DenseTanhOp, DenseOp, ReluOp, TanhOp>;

// The names before 0.2.0 (CHANGELOG.md), kept for one release: they shadowed nn::Dense, nn::Relu
// and nn::Tanh inside nn::darts.
template <class S>
using Zero [[deprecated("nasrl 0.2.0: nn::darts::Zero is ZeroOp")]] = ZeroOp<S>;
template <class S>
using Skip [[deprecated("nasrl 0.2.0: nn::darts::Skip is SkipOp")]] = SkipOp<S>;
template <class S>
using Dense [[deprecated("nasrl 0.2.0: nn::darts::Dense is DenseOp")]] = DenseOp<S>;
template <class S>
using DenseRelu [[deprecated("nasrl 0.2.0: nn::darts::DenseRelu is DenseReluOp")]] = DenseReluOp<S>;
template <class S>
using DenseTanh [[deprecated("nasrl 0.2.0: nn::darts::DenseTanh is DenseTanhOp")]] = DenseTanhOp<S>;
template <class S>
using Relu [[deprecated("nasrl 0.2.0: nn::darts::Relu is ReluOp")]] = ReluOp<S>;
template <class S>
using Tanh [[deprecated("nasrl 0.2.0: nn::darts::Tanh is TanhOp")]] = TanhOp<S>;

}  // namespace nasrl::nn::darts
