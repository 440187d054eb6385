#include <catch2/catch.hpp>
#include <cmath>
#include <nasrl/env/pendulum.hpp>
#include <nasrl/nn/darts/policy.hpp>
#include <nasrl/rl/actor.hpp>
#include <nasrl/rl/trainer.hpp>
#include <vector>

#include "../support/pendulum_return.hpp"
#include "../support/test_config.hpp"

using namespace nasrl;
using nasrl::nn::darts::SupernetConfig;

namespace {
using Policy = nn::darts::SupernetPolicy<float, 3>;
using Actor = rl::FixedActor<float, Policy>;
using Trainer = rl::Trainer<env::Pendulum, Actor>;

Actor make_actor(const SupernetConfig& config, double alpha_scale, std::uint64_t seed) {
  core::Rng rng(seed);
  auto policy = nn::darts::make_supernet_policy<float, 3>(config, env::Pendulum::act_dim, rng);
  nn::darts::set_arch_learning_rate_scale(policy, alpha_scale);
  return Actor(std::move(policy), "supernet");
}

std::vector<float> flatten(auto visit) {
  std::vector<float> values;
  visit([&](auto& param) {
    for (Index k = 0; k < param.size(); ++k) values.push_back(param.value.data()[k]);
  });
  return values;
}

}  // namespace

TEST_CASE("one PPO update moves α by alpha_lr and θ by lr (Adam's first step is lr * sign(g))",
          "[rl_darts]") {
  rl::PpoConfig config = test_config(4, 32, 1);  // exactly one Adam step
  config.epochs = 1;
  config.learning_rate = 1e-3;
  config.lr_schedule = core::Schedule::constant;
  config.adam_epsilon = 1e-12;  // so that |step| = lr for every entry with a gradient
  const SupernetConfig net{.input_size = 3, .num_cells = 1, .cell = {.width = 4}};
  const double alpha_scale = GENERATE(0.0, 1.0, 3.0);
  INFO("α learning-rate scale " << alpha_scale);
  env::VecEnv<env::Pendulum> envs(config.num_envs, 1, 1);
  Trainer trainer(config, make_actor(net, alpha_scale, 2), envs, core::Rng(3));
  auto& policy = trainer.actor().policy(0);
  const auto alpha_before = flatten([&](auto f) { policy.visit_arch_params(f); });
  const auto theta_before = flatten([&](auto f) { policy.visit_weight_params(f); });
  trainer.train(config.samples_per_iteration());
  const auto alpha_after = flatten([&](auto f) { policy.visit_arch_params(f); });
  const auto theta_after = flatten([&](auto f) { policy.visit_weight_params(f); });
  REQUIRE(alpha_before.size() == 6 * 7);  // 1 + 2 + 3 edges, 7 ops each
  for (std::size_t k = 0; k < alpha_before.size(); ++k)
    REQUIRE(std::abs(alpha_after[k] - alpha_before[k]) ==
            Approx(alpha_scale * config.learning_rate).epsilon(1e-3));
  // θ keeps the optimiser's rate (entries without a gradient, e.g. behind a dead ReLU, stay).
  double largest_theta_step = 0;
  for (std::size_t k = 0; k < theta_before.size(); ++k) {
    const double step = std::abs(theta_after[k] - theta_before[k]);
    REQUIRE(step <= config.learning_rate * (1 + 1e-3));
    largest_theta_step = std::max(largest_theta_step, step);
  }
  REQUIRE(largest_theta_step == Approx(config.learning_rate).epsilon(1e-3));
}

TEST_CASE("PPO training moves α's softmax weights away from uniform", "[rl_darts]") {
  rl::PpoConfig config = test_config(8, 64);
  config.epochs = 4;
  config.learning_rate = 3e-3;
  env::VecEnv<env::Pendulum> envs(config.num_envs, 1, 1);
  Trainer trainer(config,
                  make_actor({.input_size = 3, .num_cells = 1, .cell = {.width = 4}}, 1.0, 4), envs,
                  core::Rng(5));
  std::vector<double> first_row;
  trainer.train(5 * config.samples_per_iteration(), [&](const rl::IterationStats&) {
    if (first_row.empty())
      for (const auto& w : trainer.actor().policy(0).arch_weights()) first_row.push_back(w.weight);
  });
  const auto weights = trainer.actor().policy(0).arch_weights();
  double largest_change = 0, largest_from_uniform = 0;
  for (std::size_t k = 0; k < weights.size(); ++k) {
    largest_change = std::max(largest_change, std::abs(weights[k].weight - first_row[k]));
    largest_from_uniform = std::max(largest_from_uniform, std::abs(weights[k].weight - 1.0 / 7));
  }
  INFO("largest change after the first iteration " << largest_change << ", from uniform "
                                                   << largest_from_uniform);
  REQUIRE(largest_change > 1e-3);
  REQUIRE(largest_from_uniform > 5e-3);
}

TEST_CASE(
    "a supernet policy trained by PPO improves on Pendulum from ~-1200 to > -400 in 200k steps",
    "[rl_darts][slow]") {
  rl::PpoConfig config = test_config(16, 128);
  config.epochs = 10;
  config.learning_rate = 1e-3;
  config.gamma = 0.95;
  config.value_clip = 0.0;
  env::VecEnv<env::Pendulum> envs(config.num_envs, 1, 1);
  Trainer trainer(config,
                  make_actor({.input_size = 3, .num_cells = 1, .cell = {.width = 16}}, 1.0, 6),
                  envs, core::Rng(7));
  auto& policy = trainer.actor().policy(0);
  const double before = pendulum_mean_return(policy, trainer.obs_norm(), 10, 1000);
  trainer.train(200'000);
  const double after = pendulum_mean_return(policy, trainer.obs_norm(), 10, 1000);
  INFO("before " << before << ", after " << after << ", training return "
                 << trainer.last_stats().mean_episode_return);
  CHECK(before < -900);
  REQUIRE(after > -400);
}
