// PPO training benchmarks. Time-to-solve on Pendulum (wall-clock until the mean return of the
// last 100 training episodes reaches -200), reported with the env steps used and the final
// deterministic return; compare with RLtools' PPO Pendulum example (0.69 s, 307 200 steps).
#include <benchmark/benchmark.h>

#include <chrono>
#include <cmath>
#include <nasrl/arch/search_space.hpp>
#include <nasrl/env/bullet/quadrotor.hpp>
#include <nasrl/env/pendulum.hpp>
#include <nasrl/eval/evaluate.hpp>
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

// RLtools' PPO Pendulum example on nasrl, field by field (benchmarks/README lists the mapping):
// 4 envs x 1024 steps per iteration, 75 iterations (307 200 steps), minibatches of 256 (16 per
// iteration), 2 epochs, ReLU 64-64 actor, lr 1e-3 constant, Adam epsilon 1e-8 (PyTorch's), gamma
// 0.9, lambda 0.95, clip 0.2, no entropy bonus, state-independent std starting at 2, normalised
// observations and advantages, no return normalisation, no value clipping, no gradient clipping
// (a bound no gradient reaches). The critic is RLtools' ReLU 64-64 (`critic:1`) or nasrl's
// reference tanh 64-64 (`critic:0`). Timed: the whole training, one thread; reported: env
// steps/s and the deterministic return over 100 fresh episodes.
rl::PpoConfig rltools_pendulum_config() {
  rl::PpoConfig config;
  config.num_envs = 4;
  config.rollout_steps = 1024;
  config.env_threads = 1;
  config.epochs = 2;
  config.minibatches = 16;
  config.learning_rate = 1e-3;
  config.lr_schedule = core::Schedule::constant;
  config.adam_epsilon = 1e-8;
  config.max_grad_norm = 1e30;
  config.gamma = 0.9;
  config.gae_lambda = 0.95;
  config.clip = 0.2;
  config.value_clip = 0.0;
  config.entropy_coef = 0.0;
  config.normalize_advantages = true;
  config.normalize_observations = true;
  config.normalize_returns = false;
  config.initial_log_std = std::log(2.0);
  config.policy_hidden = {64, 64};
  config.progress = false;
  return config;
}

template <class Critic>
void rltools_config_run(benchmark::State& state) {
  const rl::PpoConfig config = rltools_pendulum_config();
  const long steps = 75 * config.samples_per_iteration();
  const auto seed = static_cast<std::uint64_t>(state.range(1));
  double deterministic_return = 0;
  for (auto _ : state) {
    state.PauseTiming();
    env::VecEnv<env::Pendulum> envs(config.num_envs, seed, 1);
    rl::Ppo<env::Pendulum, float, nn::DynamicMlp<float, nn::Relu>, Critic> ppo(config, envs,
                                                                               core::Rng{seed});
    state.ResumeTiming();
    ppo.train(steps);
    state.PauseTiming();
    env::VecEnv<env::Pendulum> eval_envs(100, 1000 + seed, 1);
    eval::EvalOptions options;
    options.episodes = 100;
    options.seed = 2000 + seed;
    deterministic_return =
        eval::evaluate_policy(ppo.policy(), eval_envs, ppo.obs_norm(), options).mean_return;
    state.ResumeTiming();
  }
  state.counters["env_steps/s"] =
      benchmark::Counter(static_cast<double>(steps) * static_cast<double>(state.iterations()),
                         benchmark::Counter::kIsRate);
  state.counters["deterministic_return"] = deterministic_return;
}

void BM_PpoPendulumRltoolsConfig(benchmark::State& state) {
  constexpr int obs = env::Pendulum::obs_dim;
  if (state.range(0) == 1)
    rltools_config_run<nn::Mlp<float, nn::Relu, obs, 64, 64, 1>>(state);
  else
    rltools_config_run<rl::DefaultCritic<float, obs>>(state);
}
BENCHMARK(BM_PpoPendulumRltoolsConfig)
    ->ArgNames({"critic", "seed"})
    ->ArgsProduct({{1, 0}, benchmark::CreateDenseRange(1, 10, 1)})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(1);

// Quadrotor training throughput with the reference layout (128 envs, rollout 64, 2 epochs,
// 4 minibatches); PPO with a 64-64 policy and HyperPPO with M = 16 over the 2800-architecture
// space, same everything else. Arguments: threads, then the untimed iterations before the 8 timed
// ones (1: a fresh run; 150: the steady state, where the Adam moments of the GHN decoder columns
// an iteration leaves unused have decayed for a while). HyperPPO's template argument is the GHN
// weight decoder's feature width (128: the HyperPPO reference; its last Linear is features x
// 65 536). Reported as env steps/s and seconds per 1 M env steps.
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
  const long iteration = quadrotor_config(1).samples_per_iteration();
  const long steps_per_run = 8 * iteration;
  long steps = 0;
  for (auto _ : state) {
    state.PauseTiming();
    auto trainer = make();
    trainer->train(state.range(1) * iteration);  // warm-up: buffers, pages, or the steady state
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

void quadrotor_args(benchmark::internal::Benchmark* b) {
  b->ArgNames({"threads", "warmup"})
      ->Args({1, 1})
      ->Args({2, 1})
      ->Args({1, 150})
      ->Args({2, 150})
      ->Unit(benchmark::kMillisecond)
      ->UseRealTime()
      ->Iterations(1);
}

void BM_PpoQuadrotor(benchmark::State& state) {
  const int threads = static_cast<int>(state.range(0));
  env::VecEnv<Quad> envs(128, 1, threads,
                         env::bullet::QuadrotorConfig::only(env::bullet::Scenario::static_goal));
  run_training(state, [&] {
    return std::make_unique<rl::Ppo<Quad>>(quadrotor_config(threads), envs, core::Rng{1});
  });
}
BENCHMARK(BM_PpoQuadrotor)->Apply(quadrotor_args);

template <int DecoderFeatures>
void BM_HyperPpoQuadrotor(benchmark::State& state) {
  const int threads = static_cast<int>(state.range(0));
  static const auto space = arch::SearchSpace::mlp();
  env::VecEnv<Quad> envs(128, 1, threads,
                         env::bullet::QuadrotorConfig::only(env::bullet::Scenario::static_goal));
  using HyperPpo =
      rl::HyperPpo<Quad, 4, float, ghn::GhnConfig{.decoder_features = DecoderFeatures}>;
  run_training(state, [&] {
    return std::make_unique<HyperPpo>(quadrotor_config(threads), space, envs, core::Rng{1});
  });
}
BENCHMARK_TEMPLATE(BM_HyperPpoQuadrotor, 128)->Apply(quadrotor_args);
BENCHMARK_TEMPLATE(BM_HyperPpoQuadrotor, 64)->Apply(quadrotor_args);
BENCHMARK_TEMPLATE(BM_HyperPpoQuadrotor, 32)->Apply(quadrotor_args);

// The main job's training loop as hyperppo_quadrotor runs it at its defaults: the 32-feature GHN,
// the KL-adaptive learning rate, 2 s training episodes, and every 40 iterations the probe curve's
// evaluation (8 architectures spread over the space, one 15 s episode each, 256 environments).
// scenario:0 is the default static goal, scenario:1 the flagship's mix (scripts/flagship).
// After 150 untimed iterations (the steady state), 80 timed ones: two probe evaluations.
// BM_MainJobConfigPpo is PPO 64-64 in the same configuration (its probe: the one policy), the
// trainer HyperPPO is compared with.
template <class MakeTrainer, class PolicyOf>
void run_main_job_loop(benchmark::State& state, std::size_t probes, MakeTrainer&& make,
                       PolicyOf&& policy_of) {
  const int threads = static_cast<int>(state.range(0));
  const bool mix = state.range(1) == 1;
  rl::PpoConfig config = quadrotor_config(threads);
  config.kl_adaptive = true;
  auto quad = mix ? env::bullet::QuadrotorConfig{}
                  : env::bullet::QuadrotorConfig::only(env::bullet::Scenario::static_goal);
  const auto judged = quad;
  quad.episode_seconds = 2.0;
  env::VecEnv<Quad> envs(config.num_envs, 1, threads, quad);
  env::VecEnv<Quad> probe_envs(256, 2, threads, judged);
  const long iteration = config.samples_per_iteration();
  long steps = 0;
  for (auto _ : state) {
    state.PauseTiming();
    auto trainer = make(config, envs);
    trainer->train(150 * iteration);
    state.ResumeTiming();
    trainer->train(trainer->env_steps() + 80 * iteration, [&](const rl::IterationStats& stats) {
      if (stats.iteration % 40 != 0) return;
      eval::EvalOptions options;
      options.episodes = 1;
      benchmark::DoNotOptimize(
          eval::evaluate_all([&](std::size_t i) { return policy_of(*trainer, i); }, probes,
                             probe_envs, trainer->obs_norm(), options));
    });
    steps += 80 * iteration;
  }
  state.counters["env_steps/s"] =
      benchmark::Counter(static_cast<double>(steps), benchmark::Counter::kIsRate);
  state.counters["s_per_1M_steps"] = benchmark::Counter(
      static_cast<double>(steps) / 1e6, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

void BM_MainJobTraining(benchmark::State& state) {
  static const auto space = arch::SearchSpace::mlp();
  std::vector<std::size_t> probe;
  for (std::size_t k = 0; k < 8; ++k) probe.push_back(k * (space.size() - 1) / 7);
  using HyperPpo = rl::HyperPpo<Quad, 4, float, ghn::GhnConfig{.decoder_features = 32}>;
  run_main_job_loop(
      state, probe.size(),
      [&](const rl::PpoConfig& config, env::VecEnv<Quad>& envs) {
        return std::make_unique<HyperPpo>(config, space, envs, core::Rng{1});
      },
      [&](HyperPpo& trainer, std::size_t i) { return trainer.ghn().estimate(space.at(probe[i])); });
}
BENCHMARK(BM_MainJobTraining)
    ->ArgNames({"threads", "scenario"})
    ->ArgsProduct({{1, 2}, {0, 1}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(1);

void BM_MainJobConfigPpo(benchmark::State& state) {
  using Ppo = rl::Ppo<Quad>;
  run_main_job_loop(
      state, 1,
      [](const rl::PpoConfig& config, env::VecEnv<Quad>& envs) {
        return std::make_unique<Ppo>(config, envs, core::Rng{1});
      },
      [](Ppo& trainer, std::size_t) { return trainer.policy(); });
}
BENCHMARK(BM_MainJobConfigPpo)
    ->ArgNames({"threads", "scenario"})
    ->ArgsProduct({{1, 2}, {0}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(1);
}  // namespace

BENCHMARK_MAIN();
