// PPO training benchmarks. Time-to-solve on Pendulum (wall-clock until the mean return of the
// last 100 training episodes reaches -200), reported with the env steps used and the final
// deterministic return; compare with RLtools' PPO Pendulum example (0.69 s, 307 200 steps).
#include <benchmark/benchmark.h>

#include <chrono>
#include <nasrl/arch/search_space.hpp>
#include <nasrl/env/bullet/quadrotor.hpp>
#include <nasrl/env/pendulum.hpp>
#include <nasrl/rl/hyper_ppo.hpp>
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

// Quadrotor training throughput with the reference layout (128 envs, rollout 64, 2 epochs,
// 4 minibatches); PPO with a 64-64 policy and HyperPPO with M = 16 over the 2800-architecture
// space, same everything else. Reported as env steps/s and seconds per 1 M env steps.
rl::PpoConfig quadrotor_config(int threads) {
  rl::PpoConfig config;
  config.num_envs = 128;
  config.rollout_steps = 64;
  config.env_threads = threads;
  config.meta_batch = 16;
  config.progress = false;
  return config;
}

template <class Make>
void run_training(benchmark::State& state, Make&& make) {
  const long steps_per_run = 8 * quadrotor_config(1).samples_per_iteration();
  long steps = 0;
  for (auto _ : state) {
    state.PauseTiming();
    auto trainer = make();
    trainer->train(quadrotor_config(1).samples_per_iteration());  // warm-up: buffers, pages
    state.ResumeTiming();
    trainer->train(trainer->env_steps() + steps_per_run);
    steps += steps_per_run;
  }
  state.counters["env_steps/s"] =
      benchmark::Counter(static_cast<double>(steps), benchmark::Counter::kIsRate);
  state.counters["s_per_1M_steps"] = benchmark::Counter(
      static_cast<double>(steps) / 1e6, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

using Quad = env::bullet::Quadrotor;

void BM_PpoQuadrotor(benchmark::State& state) {
  const int threads = static_cast<int>(state.range(0));
  env::VecEnv<Quad> envs(128, 1, threads,
                         env::bullet::QuadrotorConfig::only(env::bullet::Scenario::static_goal));
  run_training(state, [&] {
    return std::make_unique<rl::Ppo<Quad>>(quadrotor_config(threads), envs, core::Rng{1});
  });
}
BENCHMARK(BM_PpoQuadrotor)
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(1);

void BM_HyperPpoQuadrotor(benchmark::State& state) {
  const int threads = static_cast<int>(state.range(0));
  static const auto space = arch::SearchSpace::mlp();
  env::VecEnv<Quad> envs(128, 1, threads,
                         env::bullet::QuadrotorConfig::only(env::bullet::Scenario::static_goal));
  run_training(state, [&] {
    return std::make_unique<rl::HyperPpo<Quad>>(quadrotor_config(threads), space, envs,
                                                core::Rng{1});
  });
}
BENCHMARK(BM_HyperPpoQuadrotor)
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(1);
}  // namespace

BENCHMARK_MAIN();
