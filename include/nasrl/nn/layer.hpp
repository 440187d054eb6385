#pragma once
// The Layer concept shared by every nn component: a batch goes in as a (in_dim x B) matrix, one
// sample per column. forward() keeps what backward() needs in reusable workspaces (no heap
// allocation after the first call at a given batch size) and returns a reference to its output;
// backward() takes dL/dY, accumulates parameter gradients and returns a reference to dL/dX.

#include <concepts>

#include "nasrl/core/error.hpp"
#include "nasrl/core/param.hpp"
#include "nasrl/core/types.hpp"

namespace nasrl::nn {

template <class L>
concept Layer = requires(L& layer, const Batch<typename L::scalar_type, L::in_dim>& x,
                         const Batch<typename L::scalar_type, L::out_dim>& dy) {
  typename L::scalar_type;
  { L::in_dim } -> std::convertible_to<int>;
  { L::out_dim } -> std::convertible_to<int>;
  { layer.input_size() } -> std::convertible_to<Index>;
  { layer.output_size() } -> std::convertible_to<Index>;
  layer.forward(x);
  layer.backward(dy);
  layer.visit_params([](auto&) {});
};

// The parameter gradients of backward(dy) without dL/dX where the layer offers that
// (backward_params: Dense, Mlp, DynamicMlp skip their first layer's input gradient), for a
// network whose inputs are data, as a policy's and a critic's observations are; else backward(dy).
template <class L, class Derived>
void backward_params(L& layer, const Eigen::MatrixBase<Derived>& dy) {
  if constexpr (requires { layer.backward_params(dy); })
    layer.backward_params(dy);
  else
    layer.backward(dy);
}

// Checks a run-time batch against a layer's expected row count.
template <class Derived>
void require_rows(const Eigen::MatrixBase<Derived>& x, Index expected, const char* where) {
  core::require(x.rows() == expected, where, ": input has ", x.rows(), " rows, expected ", expected,
                " (one sample per column)");
}

}  // namespace nasrl::nn
