// LibTorch peer of bench_ghn: the same GHN (hidden 16, one round of forward and backward sweeps
// with a shared message MLP and GRUCell, LayerNorm, weight decoder 16-64-128-65536, bias decoder
// 16-32-512, float) written the way the HyperPPO reference does it: the last decoder layer
// computes all 256 x 256 outputs for every weight node, then the block is sliced out; autograd
// does the backward pass. Obs 18, act 4 as in bench_ghn (no layer exceeds one tile, so no
// tiling code is needed here). One thread.
// Run with OPENBLAS_NUM_THREADS=1 (checked at start-up: OpenBLAS reads it when it is loaded).

#include <benchmark/benchmark.h>
#include <torch/torch.h>

#include <cmath>
#include <cstdlib>
#include <iostream>
#include <string>
#include <vector>

namespace {

constexpr int64_t obs_dim = 18;
constexpr int64_t act_dim = 4;
constexpr int64_t hid = 16;
constexpr int64_t tile = 256;

struct TorchGhn : torch::nn::Module {
  TorchGhn()
      : embed(register_module("embed", torch::nn::Linear(1, hid))),
        message1(register_module("message1", torch::nn::Linear(hid, hid))),
        message2(register_module("message2", torch::nn::Linear(hid, hid))),
        gru(register_module("gru", torch::nn::GRUCell(hid, hid))),
        norm(register_module("norm", torch::nn::LayerNorm(torch::nn::LayerNormOptions({hid})))),
        weight1(register_module("weight1", torch::nn::Linear(hid, 64))),
        weight2(register_module("weight2", torch::nn::Linear(64, 128))),
        weight3(register_module("weight3", torch::nn::Linear(128, tile * tile))),
        bias1(register_module("bias1", torch::nn::Linear(hid, 32))),
        bias2(register_module("bias2", torch::nn::Linear(32, 2 * tile))) {}

  torch::Tensor message(const torch::Tensor& h) {
    return torch::relu(message2(torch::relu(message1(h))));
  }

  // Weights and biases of obs -> widths -> act, each layer's tensors in order.
  std::vector<torch::Tensor> estimate(const std::vector<int64_t>& widths) {
    std::vector<int64_t> dims{obs_dim};
    dims.insert(dims.end(), widths.begin(), widths.end());
    dims.push_back(act_dim);
    const auto layers = static_cast<int64_t>(dims.size()) - 1;
    std::vector<float> features{0.0f};
    for (int64_t l = 0; l < layers; ++l) {
      features.push_back(static_cast<float>(dims[l + 1]) / tile);
      features.push_back(static_cast<float>(dims[l + 1]) / tile);
    }
    const auto n = static_cast<int64_t>(features.size());
    const torch::Tensor embedded = embed(torch::tensor(features).view({n, 1}));
    std::vector<torch::Tensor> h;
    for (int64_t v = 0; v < n; ++v) h.push_back(embedded[v].view({1, hid}));
    for (int64_t v = 1; v < n; ++v) h[v] = gru(message(h[v - 1]), h[v]);
    for (int64_t v = n - 2; v >= 0; --v) h[v] = gru(message(h[v + 1]), h[v]);
    const torch::Tensor nodes = norm(torch::cat(h, 0));
    const torch::Tensor weight_nodes = nodes.slice(0, 1, n, 2);
    const torch::Tensor bias_nodes = nodes.slice(0, 2, n, 2);
    const torch::Tensor tiles = weight3(torch::relu(weight2(torch::relu(weight1(weight_nodes)))))
                                    .view({layers, tile, tile});
    const torch::Tensor raw_biases = bias2(torch::relu(bias1(bias_nodes))).view({layers, 2, tile});
    std::vector<torch::Tensor> params;
    for (int64_t l = 0; l < layers; ++l) {
      const double scale = std::sqrt(2.0 / static_cast<double>(dims[l]));
      params.push_back(tiles[l].slice(0, 0, dims[l + 1]).slice(1, 0, dims[l]) * scale);
      params.push_back(torch::tanh(0.2 * raw_biases[l][1].slice(0, 0, dims[l + 1])));
    }
    return params;
  }

  torch::nn::Linear embed, message1, message2;
  torch::nn::GRUCell gru;
  torch::nn::LayerNorm norm;
  torch::nn::Linear weight1, weight2, weight3, bias1, bias2;
};

torch::Tensor policy_forward(const std::vector<torch::Tensor>& params, torch::Tensor x) {
  const std::size_t layers = params.size() / 2;
  for (std::size_t l = 0; l < layers; ++l) {
    x = torch::addmm(params[2 * l + 1], x, params[2 * l].t());
    if (l + 1 < layers) x = torch::relu(x);
  }
  return x;
}

std::vector<int64_t> architecture(int64_t which) {
  if (which == 0) return {4};
  if (which == 1) return {64, 64};
  return {256, 256, 256, 256};
}

TorchGhn& shared_ghn() {
  static TorchGhn ghn = [] {
    torch::manual_seed(1);
    return TorchGhn();
  }();
  return ghn;
}

void BM_TorchEstimate(benchmark::State& state) {
  auto& ghn = shared_ghn();
  const auto widths = architecture(state.range(0));
  torch::NoGradGuard no_grad;
  for (auto _ : state) {
    auto params = ghn.estimate(widths);
    benchmark::DoNotOptimize(params[0].data_ptr());
  }
}

void BM_TorchEstimateBackward(benchmark::State& state) {
  auto& ghn = shared_ghn();
  const std::vector<int64_t> widths{64, 64};
  const torch::Tensor x = torch::randn({64, obs_dim});
  const torch::Tensor target = torch::randn({64, act_dim});
  for (auto _ : state) {
    auto params = ghn.estimate(widths);
    torch::mse_loss(policy_forward(params, x), target).backward();
    benchmark::DoNotOptimize(ghn.weight3->weight.grad().data_ptr());
  }
}

void BM_TorchEstimateAll(benchmark::State& state) {
  auto& ghn = shared_ghn();
  const std::vector<int64_t> choices{4, 8, 16, 32, 64, 128, 256};
  std::vector<std::vector<int64_t>> space;
  for (int depth = 1; depth <= 4; ++depth) {
    std::vector<std::size_t> digit(static_cast<std::size_t>(depth), 0);
    while (true) {
      std::vector<int64_t> widths;
      for (auto d : digit) widths.push_back(choices[d]);
      space.push_back(widths);
      std::size_t p = digit.size();
      while (p > 0 && ++digit[p - 1] == choices.size()) digit[--p] = 0;
      if (p == 0) break;
    }
  }
  torch::NoGradGuard no_grad;
  for (auto _ : state) {
    for (const auto& widths : space) {
      auto params = ghn.estimate(widths);
      benchmark::DoNotOptimize(params[0].data_ptr());
    }
  }
  state.SetLabel(std::to_string(space.size()) + " architectures");
}

}  // namespace

BENCHMARK(BM_TorchEstimate)->DenseRange(0, 2)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_TorchEstimateBackward)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_TorchEstimateAll)->Iterations(1)->Unit(benchmark::kMillisecond)->UseRealTime();

int main(int argc, char** argv) {
  const char* blas_threads = std::getenv("OPENBLAS_NUM_THREADS");
  if (blas_threads == nullptr || std::string(blas_threads) != "1") {
    std::cerr << "peer_ghn_torch: OPENBLAS_NUM_THREADS is "
              << (blas_threads ? blas_threads : "unset")
              << ", expected 1 (the comparison is single-threaded)\n";
    return 1;
  }
  torch::set_num_threads(1);
  benchmark::AddCustomContext("torch_version", TORCH_VERSION);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
