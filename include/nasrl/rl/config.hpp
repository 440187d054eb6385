#pragma once
// Hyperparameters of the PPO family, with the reference defaults of docs/design.md §5-6. One
// aggregate for PPO and HyperPPO; fields that only HyperPPO reads are marked.

#include <cstdint>
#include <ostream>
#include <string>
#include <vector>

#include "nasrl/arch/sampler.hpp"
#include "nasrl/core/adam.hpp"
#include "nasrl/core/error.hpp"
#include "nasrl/rl/gaussian.hpp"
#include "nasrl/rl/ppo_loss.hpp"

namespace nasrl::rl {

struct PpoConfig {
  // Data collection.
  int num_envs = 128;
  int rollout_steps = 64;
  // Threads of the trainer's pool, which steps the environments during the rollout (on it, not on
  // the VecEnv's own threads) and runs the update's parallel work.
  int env_threads = 2;
  std::uint64_t seed = 42;
  // Optimisation.
  int epochs = 2;
  int minibatches = 4;
  double learning_rate = 0.00295;
  core::Schedule lr_schedule = core::Schedule::linear;
  double final_learning_rate = 0.0;
  bool kl_adaptive = false;  // overrides lr_schedule; starts at learning_rate clamped to [min, max]
  double target_kl = 0.008;
  double max_learning_rate = 2e-3;
  double min_learning_rate = 1e-6;
  double adam_epsilon = 1e-6;
  double max_grad_norm = 1.0;
  // Loss.
  double gamma = 0.99;
  double gae_lambda = 0.95;
  double clip = 0.2;
  ClipMode clip_mode = ClipMode::symmetric;
  double value_clip = 1.0;
  double value_coef = 0.5;
  double entropy_coef = 0.0;
  bool normalize_advantages = true;
  // Normalisation.
  bool normalize_observations = true;
  bool normalize_returns = true;
  double reward_scale = 1.0;
  double initial_log_std = 0.0;
  // Networks: the fixed policy of regular PPO (ReLU hidden, as the GHN's target networks).
  std::vector<long> policy_hidden = {64, 64};
  // HyperPPO only.
  int meta_batch = 16;
  arch::SamplingMode sampler = arch::SamplingMode::biased;
  StdMode std_mode = StdMode::csd;
  // Output.
  bool progress = true;       // progress line on stderr
  std::string csv_log;        // per-iteration CSV, empty = none
  std::string checkpoint;     // checkpoint path, empty = none
  int checkpoint_every = 10;  // iterations

  [[nodiscard]] PpoLossConfig loss() const {
    return {.clip = clip,
            .clip_mode = clip_mode,
            .value_clip = value_clip,
            .value_coef = value_coef,
            .entropy_coef = entropy_coef};
  }
  [[nodiscard]] long samples_per_iteration() const {
    return static_cast<long>(num_envs) * rollout_steps;
  }
};

// Checks the values and the divisibility the minibatch layout needs; `groups` is the number of
// architectures per iteration (1 for PPO, meta_batch for HyperPPO).
inline constexpr long max_policy_width = 1 << 16;

inline void validate(const PpoConfig& c, int groups) {
  using core::require;
  require(c.num_envs > 0, "PpoConfig: num_envs = ", c.num_envs, ", expected > 0");
  require(c.rollout_steps > 0, "PpoConfig: rollout_steps = ", c.rollout_steps, ", expected > 0");
  require(c.env_threads > 0, "PpoConfig: env_threads = ", c.env_threads, ", expected > 0");
  require(c.epochs > 0, "PpoConfig: epochs = ", c.epochs, ", expected > 0");
  require(c.minibatches > 0, "PpoConfig: minibatches = ", c.minibatches, ", expected > 0");
  require(groups > 0 && c.num_envs % groups == 0, "PpoConfig: num_envs = ", c.num_envs,
          " is not divisible by the ", groups, " architectures per iteration");
  const long per_group = c.samples_per_iteration() / groups;
  require(per_group % c.minibatches == 0, "PpoConfig: ", per_group,
          " samples per architecture (rollout_steps * num_envs / architectures) are not "
          "divisible by minibatches = ",
          c.minibatches);
  require(c.learning_rate > 0, "PpoConfig: learning_rate = ", c.learning_rate, ", expected > 0");
  if (c.kl_adaptive) {
    require(c.min_learning_rate > 0 && c.min_learning_rate <= c.max_learning_rate,
            "PpoConfig: kl_adaptive with min_learning_rate = ", c.min_learning_rate,
            " and max_learning_rate = ", c.max_learning_rate, ", expected 0 < min <= max");
    require(c.target_kl > 0, "PpoConfig: target_kl = ", c.target_kl, ", expected > 0");
  }
  require(c.gamma > 0 && c.gamma <= 1, "PpoConfig: gamma = ", c.gamma, ", expected (0, 1]");
  require(c.gae_lambda >= 0 && c.gae_lambda <= 1, "PpoConfig: gae_lambda = ", c.gae_lambda,
          ", expected [0, 1]");
  require(c.clip > 0, "PpoConfig: clip = ", c.clip, ", expected > 0");
  require(c.max_grad_norm > 0, "PpoConfig: max_grad_norm = ", c.max_grad_norm, ", expected > 0");
  require(c.reward_scale > 0, "PpoConfig: reward_scale = ", c.reward_scale, ", expected > 0");
  require(c.meta_batch > 0, "PpoConfig: meta_batch = ", c.meta_batch, ", expected > 0");
  require(c.checkpoint_every > 0, "PpoConfig: checkpoint_every = ", c.checkpoint_every,
          ", expected > 0");
  for (long width : c.policy_hidden)
    require(width > 0 && width <= max_policy_width, "PpoConfig: policy_hidden has width ", width,
            ", expected 1..", max_policy_width);
}

// Calls f(name, field) for every field; printing and JSON are written once against this.
template <class Config, class F>
void visit_fields(Config& c, F&& f) {
  f("num_envs", c.num_envs);
  f("rollout_steps", c.rollout_steps);
  f("env_threads", c.env_threads);
  f("seed", c.seed);
  f("epochs", c.epochs);
  f("minibatches", c.minibatches);
  f("learning_rate", c.learning_rate);
  f("lr_schedule", c.lr_schedule);
  f("final_learning_rate", c.final_learning_rate);
  f("kl_adaptive", c.kl_adaptive);
  f("target_kl", c.target_kl);
  f("max_learning_rate", c.max_learning_rate);
  f("min_learning_rate", c.min_learning_rate);
  f("adam_epsilon", c.adam_epsilon);
  f("max_grad_norm", c.max_grad_norm);
  f("gamma", c.gamma);
  f("gae_lambda", c.gae_lambda);
  f("clip", c.clip);
  f("clip_mode", c.clip_mode);
  f("value_clip", c.value_clip);
  f("value_coef", c.value_coef);
  f("entropy_coef", c.entropy_coef);
  f("normalize_advantages", c.normalize_advantages);
  f("normalize_observations", c.normalize_observations);
  f("normalize_returns", c.normalize_returns);
  f("reward_scale", c.reward_scale);
  f("initial_log_std", c.initial_log_std);
  f("policy_hidden", c.policy_hidden);
  f("meta_batch", c.meta_batch);
  f("sampler", c.sampler);
  f("std_mode", c.std_mode);
  f("progress", c.progress);
  f("csv_log", c.csv_log);
  f("checkpoint", c.checkpoint);
  f("checkpoint_every", c.checkpoint_every);
}

inline const char* sampling_mode_name(arch::SamplingMode mode) {
  switch (mode) {
    case arch::SamplingMode::uniform:
      return "uniform";
    case arch::SamplingMode::biased:
      return "biased";
    case arch::SamplingMode::sequential:
      return "sequential";
  }
  return "unknown";
}

inline std::ostream& operator<<(std::ostream& out, const PpoConfig& config) {
  auto print = [&](const char* name, const auto& value) {
    using T = std::decay_t<decltype(value)>;
    out << "  " << name << " = ";
    if constexpr (std::is_same_v<T, std::vector<long>>) {
      for (std::size_t i = 0; i < value.size(); ++i) out << (i ? "-" : "") << value[i];
    } else if constexpr (std::is_same_v<T, arch::SamplingMode>) {
      out << sampling_mode_name(value);
    } else if constexpr (std::is_enum_v<T>) {
      out << to_string(value);
    } else if constexpr (std::is_same_v<T, bool>) {
      out << (value ? "true" : "false");
    } else {
      out << value;
    }
    out << "\n";
  };
  out << "PpoConfig {\n";
  visit_fields(config, print);
  return out << "}\n";
}

}  // namespace nasrl::rl
