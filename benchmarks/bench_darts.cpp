// RL-DARTS training cost (issue 7): PPO wall-clock per env step with the DARTS supernet policy
// (α and θ trained jointly), with a discretised cell, and with the plain 64-64 ReLU MLP of regular
// PPO, same trainer and settings. The target: supernet ≤ 3× the MLP. Pendulum shows the
// network's share (its physics is almost free); the walker (with Bullet) the cost in the study of
// examples/darts_walker, whose PPO settings it uses. Compare rows of the same run:
//   bench_darts --benchmark_counters_tabular=true
#include <benchmark/benchmark.h>

#include <cmath>
#include <memory>
#include <nasrl/env/pendulum.hpp>
#include <nasrl/nn/darts/policy.hpp>
#include <nasrl/nn/dynamic_mlp.hpp>
#include <nasrl/rl/ppo.hpp>
#include <string>
#include <utility>
#include <vector>

#if defined(BT_USE_DOUBLE_PRECISION)  // set by the bullet-float64 target
#include <nasrl/env/bullet/walker.hpp>
#endif

using namespace nasrl;
namespace darts = nasrl::nn::darts;

namespace {

constexpr int cell_nodes = 4;
using SupernetPolicy = darts::SupernetPolicy<float, cell_nodes>;
using CellPolicy = darts::DiscretePolicy<float>;
using MlpPolicy = nn::DynamicMlp<float, nn::Relu>;

enum class Kind { mlp, supernet, cell };

template <env::Env E>
rl::PpoConfig config_for();

template <>
rl::PpoConfig config_for<env::Pendulum>() {  // the Pendulum learning tests' settings
  rl::PpoConfig config;
  config.num_envs = 16;
  config.rollout_steps = 128;
  config.env_threads = 1;
  config.epochs = 10;
  config.minibatches = 4;
  config.learning_rate = 1e-3;
  config.gamma = 0.95;
  config.value_clip = 0.0;
  config.progress = false;
  return config;
}

#if defined(BT_USE_DOUBLE_PRECISION)
template <>
rl::PpoConfig config_for<env::bullet::Walker>() {  // darts_walker's defaults
  rl::PpoConfig config;
  config.num_envs = 16;
  config.rollout_steps = 256;
  config.env_threads = 1;
  config.epochs = 5;
  config.minibatches = 4;
  config.learning_rate = 1e-3;
  config.progress = false;
  return config;
}
#endif

darts::SupernetConfig supernet_config(Index obs_dim, Index width) {
  return {.input_size = obs_dim, .num_cells = 1, .cell = {.width = width}};
}

// Trains `iterations` PPO iterations after one warm-up iteration (buffers, first-touch pages)
// and reports the time per env step.
template <env::Env E, class Policy>
void run(benchmark::State& state, Policy policy, int iterations) {
  const rl::PpoConfig config = config_for<E>();
  env::VecEnv<E> envs(config.num_envs, 1, config.env_threads);
  rl::Ppo<E, float, Policy> trainer(config, std::move(policy), envs, core::Rng{2}, "benchmarked");
  const long per_iteration = config.samples_per_iteration();
  trainer.train(per_iteration);
  long steps = 0;
  for (auto _ : state) {
    trainer.train(trainer.env_steps() + iterations * per_iteration);
    steps += iterations * per_iteration;
  }
  state.counters["s_per_1M_env_steps"] = benchmark::Counter(
      static_cast<double>(steps) * 1e-6, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["params"] = static_cast<double>(core::num_params(trainer.actor().policy(0)));
}

template <env::Env E>
void BM_DartsPpo(benchmark::State& state) {
  const auto kind = static_cast<Kind>(state.range(0));
  const Index width = state.range(1);
  const int iterations = static_cast<int>(state.range(2));
  core::Rng rng{1};
  if (kind == Kind::mlp) {
    MlpPolicy mlp(E::obs_dim, std::vector<Index>{64, 64}, E::act_dim);
    mlp.init_orthogonal(rng, std::sqrt(2.0), 0.01);
    state.SetLabel("mlp 64-64");
    run<E>(state, std::move(mlp), iterations);
    return;
  }
  auto supernet = darts::make_supernet_policy<float, cell_nodes>(supernet_config(E::obs_dim, width),
                                                                 E::act_dim, rng);
  if (kind == Kind::supernet) {
    state.SetLabel("supernet width " + std::to_string(width) + ", 4 nodes, 7 ops");
    run<E>(state, std::move(supernet), iterations);
    return;
  }
  // A cell of the densest kind δ(α) can give: every kept edge a dense_relu op.
  supernet.visit_arch_params(
      [](auto& alpha) { alpha.value(darts::DefaultOpSet::index_of<darts::DenseReluOp>, 0) = 1; });
  CellPolicy cell = darts::discretize(supernet, 2, rng);
  state.SetLabel("discrete cell width " + std::to_string(width) + ", K = 2, dense_relu edges");
  run<E>(state, std::move(cell), iterations);
}

// Args: kind (0 mlp, 1 supernet, 2 cell), cell width, iterations per measurement.
BENCHMARK_TEMPLATE(BM_DartsPpo, env::Pendulum)
    ->Args({0, 0, 10})
    ->Args({1, 16, 10})
    ->Args({1, 32, 10})
    ->Args({2, 16, 10})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(3);

#if defined(BT_USE_DOUBLE_PRECISION)
BENCHMARK_TEMPLATE(BM_DartsPpo, env::bullet::Walker)
    ->Args({0, 0, 10})
    ->Args({1, 16, 10})
    ->Args({2, 16, 10})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(2);
#endif

}  // namespace

BENCHMARK_MAIN();
