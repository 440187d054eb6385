// PPO training benchmarks. Time-to-solve on Pendulum (wall-clock until the mean return of the
// last 100 training episodes reaches -200), reported with the env steps used and the final
// deterministic return; compare with RLtools' PPO Pendulum example (0.69 s, 307 200 steps).
#include <benchmark/benchmark.h>

#include <chrono>
#include <nasrl/env/pendulum.hpp>
#include <nasrl/rl/ppo.hpp>

using namespace nasrl;

namespace {
rl::PpoConfig pendulum_config(int epochs) {
  rl::PpoConfig config;
  config.num_envs = 16;
  config.rollout_steps = 128;
  config.env_threads = 1;
  config.epochs = epochs;
  config.minibatches = 4;
  config.learning_rate = 1e-3;
  config.gamma = 0.95;
  config.value_clip = 0.0;
  config.policy_hidden = {64, 64};
  config.progress = false;
  return config;
}

void BM_PpoPendulumTimeToMinus200(benchmark::State& state) {
  const int epochs = static_cast<int>(state.range(0));
  double steps_used = 0, final_return = 0, solved = 0;
  for (auto _ : state) {
    const rl::PpoConfig config = pendulum_config(epochs);
    env::VecEnv<env::Pendulum> envs(config.num_envs, 1, 1);
    rl::Ppo<env::Pendulum> ppo(config, envs, core::Rng{7});
    const auto start = std::chrono::steady_clock::now();
    ppo.train(2'000'000, [&](const rl::IterationStats& s) {
      if (s.mean_episode_return >= -200 && s.episodes > 0) ppo.request_stop();
    });
    state.SetIterationTime(
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    steps_used = static_cast<double>(ppo.env_steps());
    final_return = ppo.last_stats().mean_episode_return;
    solved = final_return >= -200 ? 1 : 0;
  }
  state.counters["env_steps"] = steps_used;
  state.counters["final_return"] = final_return;
  state.counters["solved"] = solved;
}
BENCHMARK(BM_PpoPendulumTimeToMinus200)
    ->Arg(2)
    ->Arg(4)
    ->Arg(10)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);
}  // namespace

BENCHMARK_MAIN();
