// The KL-adaptive learning rate of the trainer (rl_games' rule, applied after every minibatch
// update): lr / 1.5 when the minibatch's approximate KL exceeds 2 target_kl, lr * 1.5 when it is
// below target_kl / 2, clamped to [min_learning_rate, max_learning_rate]. Observed through
// IterationStats::learning_rate and Trainer::learning_rate() on Pendulum PPO runs of a few
// iterations.

#include <catch2/catch.hpp>
#include <nasrl/env/pendulum.hpp>
#include <nasrl/rl/ppo.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

#include "../support/test_config.hpp"

using namespace nasrl;

namespace {

constexpr int updates_per_iteration = 2 * 4;  // epochs x minibatches below
constexpr long steps_per_iteration = 4 * 32;

rl::PpoConfig adaptive_config(double target_kl) {
  rl::PpoConfig config = test_config(4, 32);
  config.epochs = 2;
  config.policy_hidden = {16};
  config.kl_adaptive = true;
  config.target_kl = target_kl;
  config.learning_rate = 1e-4;  // the adaptation starts here
  config.max_learning_rate = 2e-3;
  config.min_learning_rate = 1e-6;
  // A schedule the adaptive rate must override: linear decay to 0.
  config.lr_schedule = core::Schedule::linear;
  config.final_learning_rate = 0.0;
  return config;
}

// Learning rate after each iteration, as the callback sees it (checked against the trainer's).
std::vector<double> learning_rates(const rl::PpoConfig& config, int iterations) {
  env::VecEnv<env::Pendulum> envs(config.num_envs, 7, 1);
  rl::Ppo<env::Pendulum> ppo(config, envs, core::Rng{3});
  std::vector<double> rates;
  std::vector<double> kls;
  ppo.train(iterations * steps_per_iteration, [&](const rl::IterationStats& stats) {
    REQUIRE(stats.learning_rate == ppo.learning_rate());
    rates.push_back(stats.learning_rate);
    kls.push_back(stats.approx_kl);
  });
  REQUIRE(rates.size() == static_cast<std::size_t>(iterations));
  for (double kl : kls) REQUIRE(kl > 0.0);  // the policy moved: the rule had something to judge
  return rates;
}

}  // namespace

TEST_CASE("KL-adaptive lr: a KL far below target multiplies lr by 1.5 per update up to the max",
          "[trainer][kl_adaptive]") {
  rl::PpoConfig config = adaptive_config(1e9);  // every KL is < target / 2
  config.learning_rate = 1e-5;
  const auto rates = learning_rates(config, 4);
  double expected = config.learning_rate;
  for (std::size_t i = 0; i < rates.size(); ++i) {
    for (int u = 0; u < updates_per_iteration; ++u)
      expected = std::min(expected * 1.5, config.max_learning_rate);
    INFO("iteration " << i + 1);
    REQUIRE(rates[i] == expected);
  }
  // 1e-5 * 1.5^8 = 2.56e-4 after the first iteration; the second reaches the max.
  REQUIRE(rates[0] < config.max_learning_rate);
  REQUIRE(rates[1] == config.max_learning_rate);
  REQUIRE(rates.back() == config.max_learning_rate);
}

TEST_CASE("KL-adaptive lr: a KL far above target divides lr by 1.5 per update down to the min",
          "[trainer][kl_adaptive]") {
  rl::PpoConfig config = adaptive_config(1e-30);  // every positive KL is > 2 target
  config.learning_rate = 1e-3;
  const auto rates = learning_rates(config, 12);
  // Only an update whose minibatch still has the rollout's exact policy (ratio 1, KL exactly 0,
  // at most the first of an iteration) can raise lr; the others lower it, so each iteration
  // lowers lr by at least 1.5^(updates - 2) until the clamp holds it at the min.
  const double per_iteration = std::pow(1.5, updates_per_iteration - 2);
  double previous = config.learning_rate;
  for (std::size_t i = 0; i < rates.size(); ++i) {
    INFO("iteration " << i + 1 << ", lr " << rates[i] << ", previous " << previous);
    REQUIRE(rates[i] >= config.min_learning_rate);
    REQUIRE(rates[i] <=
            std::max(previous / per_iteration, config.min_learning_rate) * (1.0 + 1e-9));
    if (previous > config.min_learning_rate * 1.5) REQUIRE(rates[i] < previous);
    previous = rates[i];
  }
  REQUIRE(rates.back() == config.min_learning_rate);
}

TEST_CASE("KL-adaptive lr stays within [min, max] at the reference target",
          "[trainer][kl_adaptive]") {
  rl::PpoConfig config = adaptive_config(0.008);
  config.learning_rate = 1e-3;
  config.max_learning_rate = 1.2e-3;
  config.min_learning_rate = 8e-4;
  // The linear schedule would bring lr near 0 by the last iteration; the adaptive rate replaces
  // it and keeps within its bounds.
  const auto rates = learning_rates(config, 8);
  for (double lr : rates) {
    REQUIRE(lr >= config.min_learning_rate);
    REQUIRE(lr <= config.max_learning_rate);
  }
}
