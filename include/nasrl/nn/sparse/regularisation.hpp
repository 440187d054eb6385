#pragma once
// Implicit-sparsity tools of seed 003 §3.3.1: an L1 penalty on chosen layers' weights and
// sparse initialisation (orthogonal, then a random fraction of the weights set to zero; the
// zeroed weights stay trainable).

#include <cmath>
#include <cstddef>
#include <numeric>
#include <vector>

#include "nasrl/core/error.hpp"
#include "nasrl/core/rng.hpp"
#include "nasrl/core/types.hpp"

namespace nasrl::nn::sparse {

// Adds d(lambda * sum |w|)/dw = lambda * sign(w) to param.grad (0 at w = 0) and returns the
// penalty lambda * sum |w|.
template <class P>
double add_l1_gradient(P& param, double lambda) {
  core::require(lambda >= 0 && std::isfinite(lambda), "add_l1_gradient: lambda = ", lambda,
                ", expected a finite value >= 0");
  using S = typename P::scalar_type;
  param.grad.array() += static_cast<S>(lambda) * param.value.array().sign();
  return lambda * static_cast<double>(param.value.array().abs().sum());
}

// The L1 penalty on the `weight` of each given layer (biases are not penalised); returns the sum.
template <class... Layers>
double add_l1_penalty(double lambda, Layers&... layers) {
  return (0.0 + ... + add_l1_gradient(layers.weight, lambda));
}

// Sets round(fraction * size) entries, drawn uniformly without replacement, to exactly zero.
template <class Derived>
void zero_random_fraction(Eigen::MatrixBase<Derived>& weights, core::Rng& rng, double fraction) {
  core::require(fraction >= 0 && fraction <= 1, "zero_random_fraction: fraction = ", fraction,
                ", expected a value in [0, 1]");
  std::vector<Index> order(static_cast<std::size_t>(weights.size()));
  std::iota(order.begin(), order.end(), Index{0});
  rng.shuffle(order.begin(), order.end());
  const auto zeroed =
      static_cast<std::size_t>(std::llround(fraction * static_cast<double>(weights.size())));
  for (std::size_t k = 0; k < zeroed; ++k) {
    const Index flat = order[k];
    weights(flat % weights.rows(), flat / weights.rows()) = 0;
  }
}

// layer.init_orthogonal(rng, gain), then zero_fraction of layer.weight set to zero.
template <class L>
void init_sparse_orthogonal(L& layer, core::Rng& rng, double gain, double zero_fraction) {
  layer.init_orthogonal(rng, gain);
  zero_random_fraction(layer.weight.value, rng, zero_fraction);
}

}  // namespace nasrl::nn::sparse
