// Walker throughput (issue 4): control steps per second of one bullet::Walker on one core under
// uniform random actions (the regime of early training: a fall every ~100 steps, so resets are
// included), for 2, 3 and 4 physics substeps per 50 Hz control step, and the cost of reset().
// target_ratio = steps_per_s / 20 000, the target. Baseline measured in the same run: a
// bare Bullet world with one box btRigidBody resting on a static plane, one 200 Hz substep - the
// issue's "0.7 us per substep" reference, to tell machine load from walker cost.
// BM_WalkerJointLimitAccuracy reports the joint-limit accuracy behind the default substeps.

#include <benchmark/benchmark.h>

#include <btBulletDynamicsCommon.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "nasrl/core/rng.hpp"
#include "nasrl/env/bullet/walker.hpp"

using nasrl::env::bullet::Walker;
using nasrl::env::bullet::WalkerConfig;

namespace {

constexpr double target_steps_per_s = 20'000.0;

void BM_BulletBoxOnPlaneSubstep(benchmark::State& state) {
  btDefaultCollisionConfiguration configuration;
  btCollisionDispatcher dispatcher(&configuration);
  btDbvtBroadphase broadphase;
  btSequentialImpulseConstraintSolver solver;
  btDiscreteDynamicsWorld world(&dispatcher, &broadphase, &solver, &configuration);
  world.setGravity(btVector3(0, 0, -10));
  btStaticPlaneShape plane_shape(btVector3(0, 0, 1), 0);
  btRigidBody plane(btRigidBody::btRigidBodyConstructionInfo(0, nullptr, &plane_shape));
  world.addRigidBody(&plane);
  btBoxShape box_shape(btVector3(0.1, 0.1, 0.1));
  btVector3 inertia;
  box_shape.calculateLocalInertia(1.0, inertia);
  btRigidBody box(btRigidBody::btRigidBodyConstructionInfo(1.0, nullptr, &box_shape, inertia));
  box.setWorldTransform(btTransform(btQuaternion::getIdentity(), btVector3(0, 0, 0.1)));
  box.setActivationState(DISABLE_DEACTIVATION);
  world.addRigidBody(&box);
  for (int i = 0; i < 100; ++i) world.stepSimulation(1.0 / 200.0, 0);  // settle, warm arrays
  for (auto _ : state) {
    world.stepSimulation(1.0 / 200.0, 0);
    benchmark::DoNotOptimize(box.getWorldTransform().getOrigin().z());
  }
  state.counters["substeps_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  world.removeRigidBody(&box);
  world.removeRigidBody(&plane);
}
BENCHMARK(BM_BulletBoxOnPlaneSubstep);

void BM_WalkerRandomActions(benchmark::State& state) {
  WalkerConfig config;
  config.physics_substeps = static_cast<int>(state.range(0));
  Walker walker(config);
  nasrl::core::Rng rng(1);
  std::uint64_t episode = 0;
  walker.reset(episode);
  Walker::Action action;
  std::int64_t episodes = 0;
  for (auto _ : state) {
    for (int i = 0; i < Walker::act_dim; ++i) action[i] = rng.uniform(-1.0, 1.0);
    const auto step = walker.step(action);
    benchmark::DoNotOptimize(step.observation.data());
    if (step.terminated || step.truncated) {
      walker.reset(++episode);
      ++episodes;
    }
  }
  const auto steps = static_cast<double>(state.iterations());
  state.counters["steps_per_s"] = benchmark::Counter(steps, benchmark::Counter::kIsRate);
  state.counters["target_ratio"] =
      benchmark::Counter(steps / target_steps_per_s, benchmark::Counter::kIsRate);
  state.counters["steps_per_episode"] = steps / static_cast<double>(episodes > 0 ? episodes : 1);
}
BENCHMARK(BM_WalkerRandomActions)->ArgName("substeps")->Arg(2)->Arg(3)->Arg(4);

void BM_WalkerReset(benchmark::State& state) {
  Walker walker(WalkerConfig{});
  std::uint64_t seed = 0;
  walker.reset(seed);
  for (auto _ : state) benchmark::DoNotOptimize(walker.reset(++seed).data());
  state.counters["resets_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_WalkerReset);

// Not a speed figure: the accuracy that decides the default substeps. 100 episodes of uniform
// random actions (seeds 1000..1099, actions from Rng(1)); after every control step, how far each
// of the four joints is beyond its limit (rad). Counters: percentiles of those violations, falls,
// mean return.
void BM_WalkerJointLimitAccuracy(benchmark::State& state) {
  using Spec = Walker::Spec;
  const std::array<double, 4> lower{Spec::hip_lower, Spec::knee_lower, Spec::hip_lower,
                                    Spec::knee_lower};
  const std::array<double, 4> upper{Spec::hip_upper, Spec::knee_upper, Spec::hip_upper,
                                    Spec::knee_upper};
  constexpr int episodes = 100;
  std::vector<double> violations;
  int falls = 0;
  double total_return = 0.0;
  for (auto _ : state) {
    WalkerConfig config;
    config.physics_substeps = static_cast<int>(state.range(0));
    Walker walker(config);
    nasrl::core::Rng rng(1);
    violations.clear();
    falls = 0;
    total_return = 0.0;
    for (int e = 0; e < episodes; ++e) {
      walker.reset(1000 + static_cast<std::uint64_t>(e));
      for (;;) {
        Walker::Action action;
        for (int i = 0; i < Walker::act_dim; ++i) action[i] = rng.uniform(-1.0, 1.0);
        const auto step = walker.step(action);
        total_return += step.reward;
        const auto pose = walker.pose();
        for (std::size_t j = 0; j < 4; ++j)
          violations.push_back(std::fmax(
              0.0, std::fmax(pose.joint_angles[j] - upper[j], lower[j] - pose.joint_angles[j])));
        if (step.terminated || step.truncated) {
          falls += step.info.fell ? 1 : 0;
          break;
        }
      }
    }
  }
  std::sort(violations.begin(), violations.end());
  const auto at = [&](double q) {
    return violations[static_cast<std::size_t>(q * static_cast<double>(violations.size() - 1))];
  };
  state.counters["violation_p99"] = at(0.99);
  state.counters["violation_p999"] = at(0.999);
  state.counters["violation_max"] = violations.back();
  state.counters["falls_of_100"] = falls;
  state.counters["mean_return"] = total_return / episodes;
}
BENCHMARK(BM_WalkerJointLimitAccuracy)
    ->ArgName("substeps")
    ->Arg(2)
    ->Arg(3)
    ->Arg(4)
    ->Iterations(1)
    ->Unit(benchmark::kSecond);

}  // namespace

BENCHMARK_MAIN();
