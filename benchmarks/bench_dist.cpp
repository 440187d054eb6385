// Data-parallel HyperPPO on the quadrotor over MPI: env steps/s with 1 and 2 ranks (one training
// thread per rank, 128 or 512 environments per rank: weak scaling, as when a cluster adds nodes),
// and the share of the wall time spent in collectives (gradient exchange, normaliser merges). With
// 2 ranks, factored = 1 is the trainer's default (the GHN decoder's gradients gathered in factored
// form, the rest all-reduced) and factored = 0 the baseline that all-reduces every gradient (32 MiB
// per update). Run under mpirun with 2 ranks; only rank 0 reports:
//   mpirun -np 2 --oversubscribe build/benchmarks/bench_dist
// BM_AllreduceFloats times the transport alone for the gradient buffer's size.
// In the 1-rank case the second process waits in a barrier (Open MPI polls, so it keeps a core
// busy while rank 0 trains alone).
#include <benchmark/benchmark.h>

#include <chrono>
#include <memory>
#include <span>
#include <vector>

#include "nasrl/arch/search_space.hpp"
#include "nasrl/core/communicator.hpp"
#include "nasrl/dist/mpi.hpp"
#include "nasrl/env/bullet/quadrotor.hpp"
#include "nasrl/rl/hyper_ppo.hpp"

using namespace nasrl;

namespace {

dist::MpiCommunicator* world = nullptr;
using Quad = env::bullet::Quadrotor;

rl::PpoConfig quadrotor_config(int envs_per_rank) {
  rl::PpoConfig config;
  config.num_envs = envs_per_rank;
  config.rollout_steps = 64;
  config.env_threads = 1;
  config.meta_batch = 16;
  config.progress = false;
  return config;
}

// F: the GHN weight decoder's feature width (128: the HyperPPO reference; 32: the main job's).
template <int F>
void BM_HyperPpoQuadrotorRanks(benchmark::State& state) {
  const int ranks = static_cast<int>(state.range(0));
  const int envs_per_rank = static_cast<int>(state.range(1));
  const bool factored = state.range(2) != 0;
  const bool active = world->rank() < ranks;
  dist::MpiCommunicator part = world->split(active ? 0 : 1);
  static const auto space = arch::SearchSpace::mlp();
  const rl::PpoConfig config = quadrotor_config(envs_per_rank);
  const long iterations = 6;
  double communication = 0, seconds = 0;
  std::size_t values_per_allreduce = 0, values_gathered = 0;
  for (auto _ : state) {
    if (active) {
      env::VecEnv<Quad> envs(
          config.num_envs, core::rank_seed(1, part.rank()), 1,
          env::bullet::QuadrotorConfig::only(env::bullet::Scenario::static_goal));
      using HyperPpo = rl::HyperPpo<Quad, 4, float, ghn::GhnConfig{.decoder_features = F}>;
      auto trainer = std::make_unique<HyperPpo>(config, space, envs, core::Rng{1});
      trainer->distribute(part);
      if (!factored) trainer->actor().factor_gradients(false);
      trainer->train(trainer->env_steps() + 1);  // warm-up iteration: buffers, pages
      part.barrier();
      const auto start = std::chrono::steady_clock::now();
      trainer->train(
          trainer->env_steps() + iterations * config.samples_per_iteration() * ranks,
          [&](const rl::IterationStats& s) { communication += s.communication_seconds; });
      seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      values_per_allreduce = trainer->values_per_allreduce();
      values_gathered = trainer->values_gathered_per_update();
    }
    world->barrier();
    state.SetIterationTime(active ? seconds : 1.0);
  }
  const double steps = static_cast<double>(iterations * config.samples_per_iteration() * ranks);
  state.counters["env_steps/s"] = steps / seconds;
  state.counters["comm_fraction"] = communication / seconds;
  state.counters["allreduce_MB"] =
      static_cast<double>(values_per_allreduce * sizeof(float)) / (1024.0 * 1024.0);
  state.counters["gathered_MB"] =
      static_cast<double>(values_gathered * sizeof(float)) / (1024.0 * 1024.0);
  state.counters["updates/iter"] = config.epochs * config.minibatches;
}
// 128 environments per rank is the reference layout; 512 and 1024 show the effect of more samples
// per update (the exchanged volume does not depend on the batch). The 32-feature GHN (the main
// job's) runs the factored exchange only: its dense all-reduce baseline is the reference's case.
void ranks_layout(benchmark::internal::Benchmark* b) {
  b->ArgNames({"ranks", "envs_per_rank", "factored"})
      ->UseManualTime()
      ->Unit(benchmark::kSecond)
      ->Iterations(1);
}
BENCHMARK_TEMPLATE(BM_HyperPpoQuadrotorRanks, 128)
    ->Apply(ranks_layout)
    ->Args({1, 128, 0})
    ->Args({2, 128, 0})
    ->Args({2, 128, 1})
    ->Args({1, 512, 0})
    ->Args({2, 512, 0})
    ->Args({2, 512, 1})
    ->Args({1, 1024, 0})
    ->Args({2, 1024, 1});
BENCHMARK_TEMPLATE(BM_HyperPpoQuadrotorRanks, 32)
    ->Apply(ranks_layout)
    ->Args({1, 128, 0})
    ->Args({2, 128, 1})
    ->Args({1, 512, 0})
    ->Args({2, 512, 1});

// The transport alone: an in-place float all-reduce over both ranks of `range(0)` MiB, the size
// of HyperPPO's gradient buffer (GHN + critic + log-stds) on the default space.
void BM_AllreduceFloats(benchmark::State& state) {
  std::vector<float> buffer(static_cast<std::size_t>(state.range(0)) * 1024 * 1024 / sizeof(float),
                            1.0f);
  for (auto _ : state) {
    world->barrier();
    const auto start = std::chrono::steady_clock::now();
    world->allreduce_sum(std::span<float>(buffer));
    state.SetIterationTime(
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  }
  state.SetBytesProcessed(state.iterations() * state.range(0) * 1024 * 1024);
}
BENCHMARK(BM_AllreduceFloats)
    ->ArgName("MiB")
    ->Arg(1)
    ->Arg(32)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond)
    ->Iterations(20);

// Only rank 0 prints; the others run the same benchmarks (the collectives must match).
class SilentReporter : public benchmark::BenchmarkReporter {
 public:
  bool ReportContext(const Context&) override { return true; }
  void ReportRuns(const std::vector<Run>&) override {}
};

}  // namespace

int main(int argc, char** argv) {
  dist::MpiSession mpi(argc, argv);
  world = &mpi.world();
  core::require(world->size() >= 2, "bench_dist: launched with ", world->size(),
                " rank(s), expected mpirun -np 2");
  benchmark::Initialize(&argc, argv);
  return dist::run_or_abort(*world, [&] {
    if (world->is_root()) {
      benchmark::RunSpecifiedBenchmarks();
    } else {
      SilentReporter silent;
      benchmark::RunSpecifiedBenchmarks(&silent);
    }
    benchmark::Shutdown();
    return 0;
  });
}
