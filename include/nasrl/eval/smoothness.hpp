#pragma once
// Policy smoothness as the log dimensionless jerk (LDLJ) of seed 003 §3.2.1 (Balasubramanian et
// al. 2015) of each motor's command trajectory x(t), sampled every dt:
//   LDLJ = ln( (t2 - t1)^3 / v_peak^2 * integral_{t1}^{t2} |d^2 v / dt^2|^2 dt ),  v = dx/dt.
// Two deliberate differences from the seed's text: the exponent is 3, not 5 — with 5 the value
// has units of time^2 and grows with the episode length (the seed's value is this one plus
// 2 ln(t2 - t1)); and the sign follows the seed (no leading minus, unlike Balasubramanian et
// al.), so LOWER is smoother. A minimum-jerk movement gives ln(720 / 1.875^2) = ln 204.8.
// Derivatives are forward differences (v by the first, the jerk d^2v/dt^2 by the third), the
// integral a Riemann sum over the samples where the jerk is defined.

#include <cmath>
#include <optional>
#include <vector>

#include "nasrl/core/error.hpp"
#include "nasrl/core/types.hpp"

namespace nasrl::eval {

// nullopt when the trajectory does not move (v_peak = 0: the jerk is 0/0 there).
template <class Derived>
std::optional<double> log_dimensionless_jerk(const Eigen::MatrixBase<Derived>& trajectory,
                                             double dt) {
  const Index n = trajectory.size();
  core::require(n >= 4, "log_dimensionless_jerk: ", n,
                " samples, expected >= 4 (the jerk is a third difference)");
  core::require(dt > 0 && std::isfinite(dt), "log_dimensionless_jerk: dt = ", dt,
                ", expected a finite value > 0");
  const Eigen::ArrayXd x = trajectory.derived().template cast<double>().array().reshaped();
  double v_peak = 0;
  for (Index k = 0; k + 1 < n; ++k) v_peak = std::max(v_peak, std::abs(x(k + 1) - x(k)) / dt);
  if (v_peak == 0) return std::nullopt;
  double jerk_squared = 0;
  for (Index k = 0; k + 3 < n; ++k) {
    const double jerk = (x(k + 3) - 3 * x(k + 2) + 3 * x(k + 1) - x(k)) / (dt * dt * dt);
    jerk_squared += jerk * jerk * dt;
  }
  const double duration = static_cast<double>(n - 1) * dt;
  return std::log(std::pow(duration, 3) / (v_peak * v_peak) * jerk_squared);
}

struct SmoothnessResult {
  double mean_ldlj = NAN;  // NaN when no trajectory moved
  Index trajectories = 0;  // moving trajectories averaged
  Index skipped = 0;       // trajectories that did not move
};

// Mean LDLJ over the motors (rows) of each episode (motors x steps) and over the episodes.
inline SmoothnessResult mean_ldlj(const std::vector<Matrix<double>>& episodes, double dt) {
  SmoothnessResult result;
  double sum = 0;
  for (const auto& episode : episodes)
    for (Index motor = 0; motor < episode.rows(); ++motor) {
      const auto value = log_dimensionless_jerk(episode.row(motor), dt);
      if (value) {
        sum += *value;
        ++result.trajectories;
      } else {
        ++result.skipped;
      }
    }
  if (result.trajectories > 0) result.mean_ldlj = sum / static_cast<double>(result.trajectories);
  return result;
}

}  // namespace nasrl::eval
