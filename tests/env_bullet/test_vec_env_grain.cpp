// VecEnv's serial grain: steps too small to share run on the calling thread, large ones on the
// pool, and neither choice changes a rollout; the pool path still works when forced (the tests in
// tests/env mostly step tiny environments, which now stay on the calling thread).

#include <catch2/catch.hpp>
#include <nasrl/core/rng.hpp>
#include <nasrl/env/bullet/walker.hpp>
#include <nasrl/env/pendulum.hpp>
#include <nasrl/env/vec_env.hpp>

#include "../support/refusing_env.hpp"

#include <limits>
#include <vector>

using namespace nasrl;
using env::VecEnv;

namespace {

// Observations and rewards of `steps` steps of 64 Pendulums with alternating torques.
std::vector<double> pendulum_rollout(int threads, double serial_below, int steps,
                                     int& pooled_steps) {
  VecEnv<env::Pendulum> envs(64, 2024, threads);
  envs.set_serial_below(serial_below);
  envs.reset();
  core::Rng rng{1};
  Matrix<double, 1, Dynamic> actions(1, 64);
  std::vector<double> trace;
  pooled_steps = 0;
  for (int t = 0; t < steps; ++t) {
    for (Index i = 0; i < 64; ++i) actions(0, i) = rng.uniform(-2.0, 2.0);
    envs.step(actions);
    pooled_steps += envs.last_step_parallel() ? 1 : 0;
    trace.insert(trace.end(), envs.observations().data(),
                 envs.observations().data() + envs.observations().size());
    trace.insert(trace.end(), envs.rewards().begin(), envs.rewards().end());
  }
  return trace;
}

}  // namespace

TEST_CASE("VecEnv keeps tiny steps on the calling thread, with the same rollout as the pool",
          "[env][vec_env]") {
  int pooled_one = 0, pooled_default = 0, pooled_forced = 0;
  const auto one = pendulum_rollout(1, 20e-6, 500, pooled_one);
  const auto adaptive = pendulum_rollout(2, 20e-6, 500, pooled_default);
  const auto forced = pendulum_rollout(2, 0.0, 500, pooled_forced);
  REQUIRE(adaptive == one);
  REQUIRE(forced == one);
  REQUIRE(pooled_one == 0);
  REQUIRE(pooled_forced == 500);
  // 64 Pendulum steps take ~2 us, a tenth of the threshold: only preempted timings can send a
  // few steps to the pool.
  REQUIRE(pooled_default < 50);
}

TEST_CASE("VecEnv sends walker steps to the pool after measuring the first", "[walker][vec_env]") {
  VecEnv<env::bullet::Walker> envs(8, 3, 2);
  envs.reset();
  Matrix<double, 4, Dynamic> actions = Matrix<double, 4, Dynamic>::Constant(4, 8, 0.2);
  envs.step(actions);
  REQUIRE_FALSE(envs.last_step_parallel());  // the first step measures, alone
  REQUIRE(envs.seconds_per_env_step() > 0.0);
  // 8 walkers take ~300 us per step, far above the 20 us threshold.
  for (int t = 0; t < 5; ++t) {
    envs.step(actions);
    REQUIRE(envs.last_step_parallel());
  }
}

TEST_CASE("VecEnv's forced pool propagates worker failures; bad thresholds are refused",
          "[env][vec_env]") {
  for (int threads : {2, 3}) {
    VecEnv<RefusingEnv> envs(40, 1, threads);
    envs.set_serial_below(0.0);
    envs.reset();
    Matrix<double, 1, Dynamic> actions = Matrix<double, 1, Dynamic>::Zero(1, 40);
    actions(0, 37) = 0.9;
    actions(0, 21) = 0.75;  // the lowest failing env is reported, whichever thread ran it
    CHECK_THROWS_WITH(envs.step(actions), Catch::Contains("refused action 0.75"));
    REQUIRE(envs.last_step_parallel());
    actions.setZero();
    envs.reset();
    CHECK_NOTHROW(envs.step(actions));
  }
  VecEnv<RefusingEnv> envs(4, 1, 2);
  REQUIRE_THROWS_AS(envs.set_serial_below(-1.0), nasrl::Error);
  REQUIRE_THROWS_AS(envs.set_serial_below(std::numeric_limits<double>::quiet_NaN()), nasrl::Error);
}
