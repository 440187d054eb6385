// GHN benchmarks (issue 3): estimate for single architectures, estimate_all over the 2800-
// architecture space, estimate + backward with a batch-64 policy loss. The in-run baseline is the
// reference implementation's full decoding (all 65 536 outputs of the last decoder layer, then
// slicing), run through the same code: *_FullDecode.

#include <benchmark/benchmark.h>

#include <nasrl/arch/sampler.hpp>
#include <nasrl/arch/search_space.hpp>
#include <nasrl/core/adam.hpp>
#include <nasrl/ghn/graph_hypernetwork.hpp>
#include <vector>

using namespace nasrl;
// The GHN with the weight decoder's feature width F (128: the HyperPPO reference, the default;
// the main job's 32 cuts the decoder's last Linear, and so each optimizer step, 4x).
template <int F>
using GhnOfWidth = ghn::GraphHyperNetwork<float, ghn::GhnConfig{.decoder_features = F}>;
using Ghn = GhnOfWidth<128>;

namespace {

constexpr Index obs_dim = 18;
constexpr Index act_dim = 4;

template <int F = 128>
GhnOfWidth<F>& shared_ghn() {
  static GhnOfWidth<F> instance = [] {
    core::Rng rng{1};
    return GhnOfWidth<F>(obs_dim, act_dim, rng);
  }();
  return instance;
}

arch::Architecture architecture(int which) {
  switch (which) {
    case 0:
      return {4};
    case 1:
      return {64, 64};
    default:
      return {256, 256, 256, 256};
  }
}

template <bool Full>
void BM_Estimate(benchmark::State& state) {
  const Ghn& ghn = shared_ghn();
  const auto arch = architecture(static_cast<int>(state.range(0)));
  auto policy = ghn.make_policy(arch);
  Ghn::EstimateCache cache;
  for (auto _ : state) {
    if constexpr (Full)
      ghn.estimate_full_decode(arch, cache, policy);
    else
      ghn.estimate(arch, cache, policy);
    benchmark::DoNotOptimize(policy.weight(0).value.data());
  }
  state.SetLabel(arch.to_string());
}

// estimate, policy forward on 64 observations, MSE loss against fixed targets, policy backward,
// GHN backward: what HyperPPO does per architecture and minibatch.
template <bool Full>
void BM_EstimateBackward(benchmark::State& state) {
  Ghn& ghn = shared_ghn();
  const arch::Architecture arch{64, 64};
  auto policy = ghn.make_policy(arch);
  Ghn::EstimateCache cache;
  core::Rng rng{2};
  Matrix<float> x(obs_dim, 64), target(act_dim, 64), dy(act_dim, 64);
  for (Index k = 0; k < x.size(); ++k) x.data()[k] = static_cast<float>(rng.normal());
  for (Index k = 0; k < target.size(); ++k) target.data()[k] = static_cast<float>(rng.normal());
  for (auto _ : state) {
    if constexpr (Full)
      ghn.estimate_full_decode(arch, cache, policy);
    else
      ghn.estimate(arch, cache, policy);
    dy = (policy.forward(x) - target) * (2.0f / static_cast<float>(x.cols()));
    core::zero_grad(policy);
    policy.backward(dy);
    if constexpr (Full)
      ghn.backward_full_decode(cache, policy);
    else
      ghn.backward(cache, policy);
    benchmark::DoNotOptimize(ghn.weight_decoder().out_weight.grad.data());
  }
  state.SetLabel(arch.to_string() + ", batch 64");
}

// A HyperPPO meta-batch: 16 architectures drawn by the default (biased) sampler, with policies
// whose gradients are given (1e-3 everywhere).
template <class G>
struct MetaBatch {
  std::vector<arch::Architecture> archs;
  std::vector<typename G::EstimateCache> caches;
  std::vector<typename G::Policy> policies;
  Index params = 0;

  explicit MetaBatch(const G& ghn) {
    static const auto space = arch::SearchSpace::mlp();
    core::Rng rng{3};
    for (std::size_t id : arch::Sampler(arch::SamplingMode::biased, space).sample(rng, 16))
      archs.push_back(space.at(id));
    caches.resize(archs.size());
    for (const auto& arch : archs) {
      policies.push_back(ghn.make_policy(arch));
      params += core::num_params(policies.back());
      policies.back().visit_params([](auto& p) { p.grad.setConstant(1e-3f); });
    }
  }
};

// The GHN part of one HyperPPO minibatch: estimate and backward for a meta-batch. Batched = 1 is
// what the trainer does (estimate_batch / backward_batch: decoder rows visited once for all 16);
// batched = 0, the in-run baseline, is one architecture after the other (same result).
template <int F>
void BM_MetaBatch(benchmark::State& state) {
  const bool batched = state.range(0) != 0;
  auto& ghn = shared_ghn<F>();
  MetaBatch batch(ghn);
  auto& [archs, caches, policies, params] = batch;
  for (auto _ : state) {
    if (batched) {
      ghn.estimate_batch(archs, caches, policies);
      ghn.backward_batch(caches, policies);
    } else {
      for (std::size_t m = 0; m < archs.size(); ++m) ghn.estimate(archs[m], caches[m], policies[m]);
      for (std::size_t m = 0; m < archs.size(); ++m) ghn.backward(caches[m], policies[m]);
    }
    benchmark::DoNotOptimize(ghn.weight_decoder().out_weight.grad.data());
  }
  state.counters["policy_params"] = static_cast<double>(params);
}

// Data-parallel HyperPPO: accumulating one rank's factored decoder gradients (the records of a
// meta-batch, as above). Every rank applies the records of every rank, so this is the compute
// that the factored exchange adds per extra rank and minibatch.
template <int F>
void BM_ApplyFactored(benchmark::State& state) {
  auto& ghn = shared_ghn<F>();
  MetaBatch batch(ghn);
  ghn.estimate_batch(batch.archs, batch.caches, batch.policies);
  std::vector<float> records;
  ghn.backward_batch(batch.caches, batch.policies, &records);
  for (auto _ : state) {
    ghn.apply_factored_gradients(records, 0.5f);
    benchmark::DoNotOptimize(ghn.weight_decoder().out_weight.grad.data());
  }
  state.counters["record_MB"] =
      static_cast<double>(records.size() * sizeof(float)) / (1024.0 * 1024.0);
}

// What every HyperPPO minibatch also pays whatever its size: the gradient-norm clip and the dense
// Adam step (moments, update, zeroing) over all GHN parameters (8.5 M at width 128, 2.2 M at 32).
template <int F>
void BM_GhnOptimizerStep(benchmark::State& state) {
  auto& ghn = shared_ghn<F>();
  core::Adam adam(core::AdamConfig{});
  for (auto _ : state) {
    benchmark::DoNotOptimize(core::clip_grad_norm(1.0, ghn));
    adam.step_and_zero_grad(ghn);
  }
  state.counters["params"] = static_cast<double>(core::num_params(ghn));
}

// The memory floor of that step on this machine: the same arrays (value, gradient, two moments,
// as many floats as the GHN has) passed over once per chunk with almost no arithmetic. range(0) =
// 1: with the gradient (read and zeroed, what the dense step moves: 4 arrays read, 4 written);
// 0: without it (3 read, 3 written, the least any exact dense Adam step can move).
template <int F>
void BM_OptimizerTrafficFloor(benchmark::State& state) {
  const bool with_grad = state.range(0) != 0;
  const Index n = core::num_params(shared_ghn<F>());
  Eigen::ArrayXf value = Eigen::ArrayXf::Constant(n, 1.0f), grad = Eigen::ArrayXf::Zero(n),
                 m = Eigen::ArrayXf::Zero(n), v = Eigen::ArrayXf::Zero(n);
  constexpr Index chunk = 1024;
  for (auto _ : state) {
    for (Index begin = 0; begin < n; begin += chunk) {
      const Index k = std::min(chunk, n - begin);
      if (with_grad) {
        m.segment(begin, k) = 0.9f * m.segment(begin, k) + grad.segment(begin, k);
        v.segment(begin, k) = 0.99f * v.segment(begin, k) + grad.segment(begin, k);
        grad.segment(begin, k).setZero();
      } else {
        m.segment(begin, k) *= 0.9f;
        v.segment(begin, k) *= 0.99f;
      }
      value.segment(begin, k) -= 1e-3f * (m.segment(begin, k) + v.segment(begin, k));
    }
    benchmark::DoNotOptimize(value.data());
  }
  const double arrays = with_grad ? 8 : 6;
  state.counters["bytes_per_s"] = benchmark::Counter(
      arrays * static_cast<double>(n) * sizeof(float),
      benchmark::Counter::kIsIterationInvariantRate, benchmark::Counter::kIs1024);
}

// Into policies constructed once (the evaluation loop's case); threads = range(0).
void BM_EstimateAll(benchmark::State& state) {
  const Ghn& ghn = shared_ghn();
  const auto space = arch::SearchSpace::mlp();
  std::vector<Ghn::Policy> policies;
  for (const auto& a : space) policies.push_back(ghn.make_policy(a));
  ghn.estimate_all(space, policies, static_cast<int>(state.range(0)));  // warm-up
  for (auto _ : state) {
    ghn.estimate_all(space, policies, static_cast<int>(state.range(0)));
    benchmark::DoNotOptimize(policies.back().weight(0).value.data());
  }
  state.SetLabel(std::to_string(space.size()) + " architectures");
}

// Including the construction of the 2800 DynamicMlps (value, grad and Adam moments of each).
void BM_EstimateAllAllocating(benchmark::State& state) {
  const Ghn& ghn = shared_ghn();
  const auto space = arch::SearchSpace::mlp();
  for (auto _ : state) {
    auto policies = ghn.estimate_all(space, static_cast<int>(state.range(0)));
    benchmark::DoNotOptimize(policies.back().weight(0).value.data());
  }
}

}  // namespace

BENCHMARK_TEMPLATE(BM_Estimate, false)->DenseRange(0, 2)->Unit(benchmark::kMicrosecond);
BENCHMARK_TEMPLATE(BM_Estimate, true)
    ->Name("BM_Estimate_FullDecode")
    ->DenseRange(0, 2)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_TEMPLATE(BM_EstimateBackward, false)->Unit(benchmark::kMicrosecond);
BENCHMARK_TEMPLATE(BM_EstimateBackward, true)
    ->Name("BM_EstimateBackward_FullDecode")
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_TEMPLATE(BM_MetaBatch, 128)
    ->ArgName("batched")
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_MetaBatch, 32)->ArgName("batched")->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_ApplyFactored, 128)->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_ApplyFactored, 32)->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_GhnOptimizerStep, 128)->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_GhnOptimizerStep, 32)->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_OptimizerTrafficFloor, 128)
    ->ArgName("with_grad")
    ->Arg(1)
    ->Arg(0)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_OptimizerTrafficFloor, 32)
    ->ArgName("with_grad")
    ->Arg(1)
    ->Arg(0)
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_EstimateAll)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_EstimateAllAllocating)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

BENCHMARK_MAIN();
