// A warm PPO trainer allocates nothing per iteration: the rollout, the minibatches, the policy and
// critic workspaces (one per batch width, see nn::Dense), the rewards and the finished-episode
// records all reuse their storage. Two counters: operator new, and Eigen's own mallocs (Eigen does
// not use operator new); an executable of its own, so that every translation unit sees the probe.
#include "../support/eigen_malloc_probe.hpp"  // before every Eigen include

#include "../support/counting_new.hpp"

#include <catch2/catch.hpp>
#include <cmath>
#include <nasrl/env/pendulum.hpp>
#include <nasrl/rl/ppo.hpp>

#include "../support/test_config.hpp"

using namespace nasrl;

TEST_CASE("a warm PPO trainer allocates nothing per iteration, across episode ends",
          "[trainer][alloc]") {
  rl::PpoConfig config = test_config(16, 32);
  env::VecEnv<env::Pendulum> envs(config.num_envs, 1, 1);
  rl::Ppo<env::Pendulum> ppo(config, envs, core::Rng{3});
  const long per_iteration = config.samples_per_iteration();
  ppo.train(3 * per_iteration);
  const long before = operator_new_calls.load();
  const long eigen_before = eigen_mallocs_while_forbidden.load();
  Eigen::internal::set_is_malloc_allowed(false);
  // 57 more iterations, 1824 steps: every env ends 9 episodes (200 steps each), 144 in all, so
  // the progress line's window of the last 100 episodes wraps around.
  ppo.train(60 * per_iteration);
  Eigen::internal::set_is_malloc_allowed(true);
  CHECK(operator_new_calls.load() - before == 0);
  CHECK(eigen_mallocs_while_forbidden.load() - eigen_before == 0);
  CHECK(ppo.iteration() == 60);
  CHECK(std::isfinite(ppo.last_stats().mean_episode_return));
}
