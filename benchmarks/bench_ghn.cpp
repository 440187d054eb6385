// GHN benchmarks (issue 3): estimate for single architectures, estimate_all over the 2800-
// architecture space, estimate + backward with a batch-64 policy loss. The in-run baseline is the
// reference implementation's full decoding (all 65 536 outputs of the last decoder layer, then
// slicing), run through the same code: *_FullDecode.

#include <benchmark/benchmark.h>

#include <nasrl/arch/search_space.hpp>
#include <nasrl/ghn/graph_hypernetwork.hpp>

using namespace nasrl;
using Ghn = ghn::GraphHyperNetwork<float>;

namespace {

constexpr Index obs_dim = 18;
constexpr Index act_dim = 4;

Ghn& shared_ghn() {
  static Ghn instance = [] {
    core::Rng rng{1};
    return Ghn(obs_dim, act_dim, rng);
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
BENCHMARK(BM_EstimateAll)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_EstimateAllAllocating)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

BENCHMARK_MAIN();
