#pragma once
// The gradient test every layer shares: loss = sum(c .* f(x)) with fixed random x and c (so
// every output entry gets a distinct gradient), checked against central differences for every
// parameter entry and for the input, in double.
#include <catch2/catch.hpp>
#include <cstdint>
#include <nasrl/core/param.hpp>
#include <nasrl/core/rng.hpp>
#include <nasrl/nn/gradient_check.hpp>

template <class Model>
void check_model(Model& model, nasrl::Index in, nasrl::Index out, nasrl::Index batch,
                 std::uint64_t seed, double input_scale = 1.0) {
  using nasrl::Matrix;
  nasrl::core::Rng rng{seed};
  Matrix<double> x(in, batch), c(out, batch);
  for (nasrl::Index k = 0; k < x.size(); ++k) x.data()[k] = input_scale * rng.normal();
  for (nasrl::Index k = 0; k < c.size(); ++k) c.data()[k] = rng.normal();
  auto loss = [&] { return (model.forward(x).array() * c.array()).sum(); };
  auto backward = [&] { model.backward(c); };
  const auto params = nasrl::nn::check_param_gradients(model, loss, backward);
  INFO(params.worst);
  REQUIRE(params.entries == nasrl::core::num_params(model));
  REQUIRE(params.passed(1e-6));

  nasrl::core::zero_grad(model);
  model.forward(x);
  const Matrix<double> dx = model.backward(c);
  const auto inputs = nasrl::nn::check_input_gradient(x, dx, [&](const Matrix<double>& probe) {
    return (model.forward(probe).array() * c.array()).sum();
  });
  INFO(inputs.worst);
  REQUIRE(inputs.passed(1e-6));
}
