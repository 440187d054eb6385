#pragma once
// Finite-difference gradient checks (central differences, double precision) used by the tests
// of every component. The error of one entry is |analytic - numeric| / max(|analytic|,
// |numeric|, scale_floor): relative for ordinary gradients, absolute for ones near zero where
// the difference quotient itself is noise.

#include <algorithm>
#include <cmath>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include "nasrl/core/param.hpp"
#include "nasrl/core/types.hpp"

namespace nasrl::nn {

struct GradientCheckResult {
  double max_error = 0.0;
  Index entries = 0;
  std::string worst;  // where the largest error was, with both values

  [[nodiscard]] bool passed(double tolerance = 1e-6) const { return max_error < tolerance; }
};

struct GradientCheckOptions {
  double step = 1e-6;
  double scale_floor = 1e-2;
};

namespace detail {
inline void record(GradientCheckResult& result, double analytic, double numeric, double floor,
                   const std::string& where) {
  const double scale = std::max({std::abs(analytic), std::abs(numeric), floor});
  const double error = std::abs(analytic - numeric) / scale;
  ++result.entries;
  if (!(error <= result.max_error)) {  // also catches NaN
    result.max_error = std::isnan(error) ? INFINITY : error;
    std::ostringstream text;
    text << where << ": analytic " << analytic << ", numeric " << numeric;
    result.worst = text.str();
  }
}
}  // namespace detail

// Checks the gradients that `backward()` accumulates into model's parameters against central
// differences of `loss()`. loss() runs the forward pass and returns the scalar loss; backward()
// runs the backward pass of the most recent forward (the checker zeroes gradients before).
template <class Model, class LossFn, class BackwardFn>
GradientCheckResult check_param_gradients(Model& model, LossFn&& loss, BackwardFn&& backward,
                                          GradientCheckOptions options = {}) {
  core::zero_grad(model);
  loss();
  backward();
  std::vector<Matrix<double>> analytic;
  model.visit_params([&](auto& param) { analytic.push_back(param.grad.template cast<double>()); });

  GradientCheckResult result;
  std::size_t index = 0;
  model.visit_params([&](auto& param) {
    for (Index k = 0; k < param.size(); ++k) {
      auto& entry = param.value.data()[k];
      const auto original = entry;
      entry = original + options.step;
      const double plus = loss();
      entry = original - options.step;
      const double minus = loss();
      entry = original;
      const double numeric = (plus - minus) / (2 * options.step);
      detail::record(result, analytic[index].data()[k], numeric, options.scale_floor,
                     "param " + std::to_string(index) + " entry " + std::to_string(k));
    }
    ++index;
  });
  return result;
}

// Checks dL/dx: loss_of(x) evaluates the loss at input x, `analytic` is the gradient to verify.
template <class LossOfInput>
GradientCheckResult check_input_gradient(const Matrix<double>& x, const Matrix<double>& analytic,
                                         LossOfInput&& loss_of, GradientCheckOptions options = {}) {
  core::require(analytic.rows() == x.rows() && analytic.cols() == x.cols(),
                "check_input_gradient: analytic gradient is ", analytic.rows(), "x",
                analytic.cols(), ", expected the input's ", x.rows(), "x", x.cols());
  GradientCheckResult result;
  Matrix<double> probe = x;
  for (Index k = 0; k < x.size(); ++k) {
    probe.data()[k] = x.data()[k] + options.step;
    const double plus = loss_of(probe);
    probe.data()[k] = x.data()[k] - options.step;
    const double minus = loss_of(probe);
    probe.data()[k] = x.data()[k];
    detail::record(result, analytic.data()[k], (plus - minus) / (2 * options.step),
                   options.scale_floor, "input entry " + std::to_string(k));
  }
  return result;
}

}  // namespace nasrl::nn
