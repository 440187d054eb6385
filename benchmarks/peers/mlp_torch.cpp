// LibTorch peer of bench_nn: the same MLPs (18 -> 64 -> 64 -> 4 and 256 -> 256 -> 256, tanh
// hidden, linear output, float) at the same batch sizes, forward and forward+backward, on one
// thread. The input requires grad so that backward computes the first layer's dL/dX too, the
// same work as nasrl's Mlp::backward, which always returns dL/dX. Forward alone runs under
// NoGradGuard (no autograd graph), LibTorch's fastest inference path.
// Run with OPENBLAS_NUM_THREADS=1 (checked at start-up: OpenBLAS reads it when it is loaded).

#include <benchmark/benchmark.h>
#include <torch/torch.h>

#include <cstdlib>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

namespace {

const std::vector<int64_t> small_widths{18, 64, 64, 4};
const std::vector<int64_t> wide_widths{256, 256, 256};

torch::nn::Sequential make_mlp(const std::vector<int64_t>& widths) {
  torch::nn::Sequential model;
  for (std::size_t i = 0; i + 1 < widths.size(); ++i) {
    model->push_back(torch::nn::Linear(widths[i], widths[i + 1]));
    if (i + 2 < widths.size()) model->push_back(torch::nn::Tanh());
  }
  return model;
}

double forward_flops_per_sample(const std::vector<int64_t>& widths) {
  double flops = 0;
  for (std::size_t i = 0; i + 1 < widths.size(); ++i)
    flops += 2.0 * static_cast<double>(widths[i] * widths[i + 1]);
  return flops;
}

void set_counters(benchmark::State& state, const std::vector<int64_t>& widths, int64_t batch,
                  double passes) {
  state.SetItemsProcessed(state.iterations() * batch);
  state.counters["GFLOP/s"] = benchmark::Counter(
      passes * forward_flops_per_sample(widths) * static_cast<double>(batch) * 1e-9,
      benchmark::Counter::kIsIterationInvariantRate);
}

void run_forward(benchmark::State& state, const std::vector<int64_t>& widths) {
  const int64_t batch = state.range(0);
  torch::manual_seed(1);
  auto model = make_mlp(widths);
  const torch::Tensor x = torch::randn({batch, widths.front()});
  torch::NoGradGuard no_grad;
  model->forward(x);
  for (auto _ : state) {
    torch::Tensor y = model->forward(x);
    benchmark::DoNotOptimize(y.data_ptr());
  }
  set_counters(state, widths, batch, 1.0);
}

void run_forward_backward(benchmark::State& state, const std::vector<int64_t>& widths) {
  const int64_t batch = state.range(0);
  torch::manual_seed(1);
  auto model = make_mlp(widths);
  const torch::Tensor x = torch::randn({batch, widths.front()}).requires_grad_(true);
  const torch::Tensor dy = torch::randn({batch, widths.back()});
  model->forward(x).backward(dy);  // allocates the .grad tensors; later calls accumulate
  for (auto _ : state) {
    model->forward(x).backward(dy);
    benchmark::DoNotOptimize(x.grad().data_ptr());
  }
  set_counters(state, widths, batch, 3.0);
}

void BM_Torch_18_64_64_4_Forward(benchmark::State& state) {
  run_forward(state, small_widths);
}
void BM_Torch_18_64_64_4_ForwardBackward(benchmark::State& state) {
  run_forward_backward(state, small_widths);
}
void BM_Torch_256_256_256_Forward(benchmark::State& state) {
  run_forward(state, wide_widths);
}
void BM_Torch_256_256_256_ForwardBackward(benchmark::State& state) {
  run_forward_backward(state, wide_widths);
}

void small_batches(benchmark::internal::Benchmark* b) {
  b->ArgName("batch")->Arg(1)->Arg(64)->Arg(1024)->MinWarmUpTime(0.2);
}
void wide_batches(benchmark::internal::Benchmark* b) {
  b->ArgName("batch")->Arg(4096)->MinWarmUpTime(0.5)->Unit(benchmark::kMillisecond);
}

// Which BLAS the process really loaded (Debian picks libblas.so.3 through alternatives).
std::string loaded_blas() {
  std::ifstream maps("/proc/self/maps");
  std::string line;
  while (std::getline(maps, line)) {
    if (line.find("blas") != std::string::npos) return line.substr(line.find('/'));
  }
  return "none found";
}

}  // namespace

BENCHMARK(BM_Torch_18_64_64_4_Forward)->Apply(small_batches);
BENCHMARK(BM_Torch_18_64_64_4_ForwardBackward)->Apply(small_batches);
BENCHMARK(BM_Torch_256_256_256_Forward)->Apply(wide_batches);
BENCHMARK(BM_Torch_256_256_256_ForwardBackward)->Apply(wide_batches);

int main(int argc, char** argv) {
  const char* blas_threads = std::getenv("OPENBLAS_NUM_THREADS");
  if (blas_threads == nullptr || std::string(blas_threads) != "1") {
    std::cerr << "peer_mlp_torch: OPENBLAS_NUM_THREADS is "
              << (blas_threads ? blas_threads : "unset")
              << ", expected 1 (the comparison is single-threaded)\n";
    return 1;
  }
  torch::set_num_threads(1);
  benchmark::AddCustomContext("torch_version", TORCH_VERSION);
  benchmark::AddCustomContext("torch_threads", std::to_string(torch::get_num_threads()));
  benchmark::AddCustomContext("blas", loaded_blas());
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
