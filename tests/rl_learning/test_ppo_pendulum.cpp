#include <catch2/catch.hpp>
#include <nasrl/env/pendulum.hpp>
#include <nasrl/rl/ppo.hpp>

#include "../support/pendulum_return.hpp"
#include "../support/test_config.hpp"

using namespace nasrl;

namespace {
rl::PpoConfig pendulum_config() {
  rl::PpoConfig config = test_config(16, 128);
  config.epochs = 10;
  config.learning_rate = 1e-3;
  config.lr_schedule = core::Schedule::linear;
  config.gamma = 0.95;
  config.gae_lambda = 0.95;
  config.value_clip = 0.0;
  config.policy_hidden = {64, 64};
  return config;
}
}  // namespace

TEST_CASE("PPO learns Pendulum from random-policy level to better than -400", "[ppo][slow]") {
  const rl::PpoConfig config = pendulum_config();
  env::VecEnv<env::Pendulum> envs(config.num_envs, 1, config.env_threads);
  rl::Ppo<env::Pendulum> ppo(config, envs, core::Rng{7});
  const double before = pendulum_mean_return(ppo.policy(), ppo.obs_norm(), 10, 1000);
  ppo.train(300'000);
  const double after = pendulum_mean_return(ppo.policy(), ppo.obs_norm(), 10, 1000);
  INFO("before " << before << ", after " << after << ", training return "
                 << ppo.last_stats().mean_episode_return);
  CHECK(before < -900);
  REQUIRE(after > -400);
}
