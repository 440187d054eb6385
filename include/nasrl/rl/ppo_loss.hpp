#pragma once
// The PPO loss (Schulman et al. 2017, with the "37 details"): clipped surrogate, clipped value
// loss, entropy bonus. The policy and value parts are separate functions because HyperPPO
// evaluates the policy part per architecture slice of a minibatch and the value part once for
// the whole minibatch; `denominator` is the number of samples the mean runs over, so slices add
// up to the minibatch mean. Each returns its loss and writes its gradient.

#include <algorithm>
#include <cmath>
#include <string>

#include "nasrl/core/error.hpp"
#include "nasrl/core/types.hpp"
#include "nasrl/rl/gaussian.hpp"

namespace nasrl::rl {

// symmetric: ratio clipped to [1 - eps, 1 + eps]; inverse: [1 / (1 + eps), 1 + eps].
enum class ClipMode { symmetric, inverse };

inline std::string to_string(ClipMode mode) {
  return mode == ClipMode::symmetric ? "symmetric" : "inverse";
}
inline ClipMode clip_mode_from_string(const std::string& text) {
  if (text == "symmetric") return ClipMode::symmetric;
  if (text == "inverse") return ClipMode::inverse;
  core::fail("clip mode '", text, "' is unknown, expected 'symmetric' or 'inverse'");
}

struct PpoLossConfig {
  double clip = 0.2;
  ClipMode clip_mode = ClipMode::symmetric;
  double value_clip = 1.0;  // <= 0 disables value clipping
  double value_coef = 0.5;
  double entropy_coef = 0.0;
};

// Sums over samples (divided by the denominator), so slices can be accumulated.
struct PpoLossStats {
  double policy_loss = 0;
  double value_loss = 0;
  double entropy = 0;
  double approx_kl = 0;
  double clip_fraction = 0;

  [[nodiscard]] double total(const PpoLossConfig& config) const {
    return policy_loss + config.value_coef * value_loss - config.entropy_coef * entropy;
  }
  PpoLossStats& operator+=(const PpoLossStats& other) {
    policy_loss += other.policy_loss;
    value_loss += other.value_loss;
    entropy += other.entropy;
    approx_kl += other.approx_kl;
    clip_fraction += other.clip_fraction;
    return *this;
  }
};

// Clipped surrogate + entropy of one slice. mean, actions: A x B; log_std: A; old_log_prob,
// advantages: B. Writes d(total)/d(mean) into d_mean (A x B) and ADDS d(total)/d(log_std).
template <class Scalar, class OldLogProb, class Advantages, class LogStd, class DLogStd>
PpoLossStats ppo_policy_loss(const PpoLossConfig& config, const Batch<Scalar>& mean,
                             const Batch<Scalar>& actions, const LogStd& log_std,
                             const OldLogProb& old_log_prob, const Advantages& advantages,
                             double denominator, Batch<Scalar>& d_mean, DLogStd& d_log_std) {
  const Index act_dim = mean.rows();
  const Index batch = mean.cols();
  core::require(actions.rows() == act_dim && actions.cols() == batch && log_std.size() == act_dim &&
                    old_log_prob.size() == batch && advantages.size() == batch &&
                    d_log_std.size() == act_dim,
                "ppo_policy_loss: inconsistent shapes: mean ", act_dim, "x", batch, ", actions ",
                actions.rows(), "x", actions.cols(), ", log_std ", log_std.size(),
                ", old_log_prob ", old_log_prob.size(), ", advantages ", advantages.size());
  core::require(denominator > 0, "ppo_policy_loss: denominator ", denominator, ", expected > 0");
  const double low =
      config.clip_mode == ClipMode::symmetric ? 1.0 - config.clip : 1.0 / (1.0 + config.clip);
  const double high = 1.0 + config.clip;
  d_mean.resize(act_dim, batch);
  PpoLossStats stats;
  const double scale = 1.0 / denominator;
  for (Index j = 0; j < batch; ++j) {
    const double log_prob = gaussian_log_prob(actions.col(j), mean.col(j), log_std);
    const double log_ratio = log_prob - static_cast<double>(old_log_prob[j]);
    const double ratio = std::exp(log_ratio);
    const double advantage = static_cast<double>(advantages[j]);
    const double unclipped = ratio * advantage;
    const double clipped = std::clamp(ratio, low, high) * advantage;
    const bool clip_active = clipped < unclipped;
    stats.policy_loss -= std::min(unclipped, clipped) * scale;
    stats.approx_kl += ((ratio - 1.0) - log_ratio) * scale;
    stats.clip_fraction += (ratio < low || ratio > high ? 1.0 : 0.0) * scale;
    // d(-min)/d(log_prob): -A * ratio where the unclipped term is the minimum, else 0.
    const double d_log_prob = clip_active ? 0.0 : -advantage * ratio * scale;
    for (Index i = 0; i < act_dim; ++i) {
      const double inv_var = std::exp(-2.0 * static_cast<double>(log_std[i]));
      const double diff = static_cast<double>(actions(i, j)) - static_cast<double>(mean(i, j));
      d_mean(i, j) = static_cast<Scalar>(d_log_prob * diff * inv_var);
      d_log_std[i] += static_cast<Scalar>(d_log_prob * (diff * diff * inv_var - 1.0));
    }
  }
  const double entropy = gaussian_entropy(log_std);
  stats.entropy = entropy * static_cast<double>(batch) * scale;
  for (Index i = 0; i < act_dim; ++i)
    d_log_std[i] -= static_cast<Scalar>(config.entropy_coef * static_cast<double>(batch) * scale);
  return stats;
}

// 0.5 * mean(max((v - R)^2, (v_old + clip(v - v_old, +-c) - R)^2)), times value_coef in the
// gradient: writes d(value_coef * value_loss)/d(values) into d_values (1 x B).
template <class Scalar, class OldValues, class Returns>
double ppo_value_loss(const PpoLossConfig& config, const Batch<Scalar, 1>& values,
                      const OldValues& old_values, const Returns& returns, double denominator,
                      Batch<Scalar, 1>& d_values) {
  const Index batch = values.cols();
  core::require(old_values.size() == batch && returns.size() == batch, "ppo_value_loss: ", batch,
                " values but ", old_values.size(), " old values and ", returns.size(), " returns");
  core::require(denominator > 0, "ppo_value_loss: denominator ", denominator, ", expected > 0");
  d_values.resize(1, batch);
  double loss = 0;
  const double scale = 1.0 / denominator;
  for (Index j = 0; j < batch; ++j) {
    const double v = static_cast<double>(values(0, j));
    const double target = static_cast<double>(returns[j]);
    const double error = v - target;
    double gradient = error;
    double squared = error * error;
    if (config.value_clip > 0) {
      const double old = static_cast<double>(old_values[j]);
      const double shift = std::clamp(v - old, -config.value_clip, config.value_clip);
      const double clipped_error = old + shift - target;
      if (clipped_error * clipped_error > squared) {
        squared = clipped_error * clipped_error;
        gradient = std::abs(v - old) < config.value_clip ? clipped_error : 0.0;
      }
    }
    loss += 0.5 * squared * scale;
    d_values(0, j) = static_cast<Scalar>(config.value_coef * gradient * scale);
  }
  return loss;
}

}  // namespace nasrl::rl
