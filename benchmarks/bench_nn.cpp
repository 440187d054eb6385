// MLP forward and forward+backward throughput (issue 2), single-threaded, float.
// Shapes: 18 -> 64 -> 64 -> 4 (tanh hidden, linear output) at batch 1, 64, 1024 and
// 256 -> 256 -> 256 (tanh hidden) at batch 4096, for the compile-time nn::Mlp and the run-time
// nn::DynamicMlp. The ceiling is the same chain of plain Eigen GEMMs (no bias, no activation),
// plus a square n = 1024 GEMM for the machine's peak.
// FLOPs: 2 * in * out per layer per sample for forward; 3x that for forward+backward (the
// forward product, dL/dW and dL/dX of every layer, the first layer's dL/dX included).
// BM_Dense_ForwardBackward: one tanh layer width -> width at the batch sizes the library runs
// (policies, minibatches, the evaluation of wide architectures), to place the BLAS threshold:
// bench_nn_blas (-DNASRL_BLAS=ON) runs the same source with nasrl::blas, bench_nn_blas_all with
// every product through the BLAS.
// All buffers are allocated and touched before timing: first touch of fresh memory costs about
// 11 us per 4 KiB page on these machines (docs/design.md §2).

#include <benchmark/benchmark.h>

#include <Eigen/Core>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include "nasrl/core/rng.hpp"
#include "nasrl/nn/dense.hpp"
#include "nasrl/nn/dynamic_mlp.hpp"
#include "nasrl/nn/mlp.hpp"

#ifdef _OPENMP
#error "bench_nn measures one thread: build without OpenMP so that Eigen stays single-threaded"
#endif

using namespace nasrl;

namespace {

using Scalar = float;
using SmallMlp = nn::Mlp<Scalar, nn::Tanh, 18, 64, 64, 4>;
// A compile-time 256 -> 256 -> 256 Mlp does not compile: its 256 x 256 fixed-size weights exceed
// Eigen's 128 KiB fixed-size object limit (EIGEN_STACK_ALLOCATION_LIMIT), so that shape is
// measured with DynamicMlp only.

const std::vector<Index> small_widths{18, 64, 64, 4};
const std::vector<Index> wide_widths{256, 256, 256};

double forward_flops_per_sample(const std::vector<Index>& widths) {
  double flops = 0;
  for (std::size_t i = 0; i + 1 < widths.size(); ++i)
    flops += 2.0 * static_cast<double>(widths[i] * widths[i + 1]);
  return flops;
}

void set_counters(benchmark::State& state, const std::vector<Index>& widths, Index batch,
                  double passes) {
  state.SetItemsProcessed(state.iterations() * batch);
  state.counters["GFLOP/s"] = benchmark::Counter(
      passes * forward_flops_per_sample(widths) * static_cast<double>(batch) * 1e-9,
      benchmark::Counter::kIsIterationInvariantRate);
}

Matrix<Scalar> random_batch(Index rows, Index batch, core::Rng& rng) {
  Matrix<Scalar> m(rows, batch);
  for (Index k = 0; k < m.size(); ++k) m.data()[k] = static_cast<Scalar>(rng.normal());
  return m;
}

std::unique_ptr<nn::DynamicMlp<Scalar, nn::Tanh>> make_dynamic(const std::vector<Index>& widths,
                                                               core::Rng& rng) {
  const std::vector<Index> hidden(widths.begin() + 1, widths.end() - 1);
  auto model =
      std::make_unique<nn::DynamicMlp<Scalar, nn::Tanh>>(widths.front(), hidden, widths.back());
  model->init_orthogonal(rng, 1.0, 0.01);
  return model;
}

std::unique_ptr<SmallMlp> make_static(core::Rng& rng) {
  auto model = std::make_unique<SmallMlp>();
  model->init_orthogonal(rng, 1.0, 0.01);
  return model;
}

template <class Model>
void run_forward(benchmark::State& state, Model& model, const std::vector<Index>& widths) {
  const Index batch = state.range(0);
  core::Rng rng{2};
  const Matrix<Scalar> x = random_batch(widths.front(), batch, rng);
  model.forward(x);  // sizes the workspaces
  for (auto _ : state) benchmark::DoNotOptimize(model.forward(x).data());
  set_counters(state, widths, batch, 1.0);
}

template <class Model>
void run_forward_backward(benchmark::State& state, Model& model, const std::vector<Index>& widths) {
  const Index batch = state.range(0);
  core::Rng rng{3};
  const Matrix<Scalar> x = random_batch(widths.front(), batch, rng);
  const Matrix<Scalar> dy = random_batch(widths.back(), batch, rng);
  model.forward(x);
  model.backward(dy);
  for (auto _ : state) {
    model.forward(x);
    benchmark::DoNotOptimize(model.backward(dy).data());
  }
  set_counters(state, widths, batch, 3.0);
}

void BM_Mlp_18_64_64_4_Forward(benchmark::State& state) {
  core::Rng rng{1};
  auto model = make_static(rng);
  run_forward(state, *model, small_widths);
}
void BM_Mlp_18_64_64_4_ForwardBackward(benchmark::State& state) {
  core::Rng rng{1};
  auto model = make_static(rng);
  run_forward_backward(state, *model, small_widths);
}
void BM_DynamicMlp_18_64_64_4_Forward(benchmark::State& state) {
  core::Rng rng{1};
  auto model = make_dynamic(small_widths, rng);
  run_forward(state, *model, small_widths);
}
void BM_DynamicMlp_18_64_64_4_ForwardBackward(benchmark::State& state) {
  core::Rng rng{1};
  auto model = make_dynamic(small_widths, rng);
  run_forward_backward(state, *model, small_widths);
}
void BM_DynamicMlp_256_256_256_Forward(benchmark::State& state) {
  core::Rng rng{1};
  auto model = make_dynamic(wide_widths, rng);
  run_forward(state, *model, wide_widths);
}
void BM_DynamicMlp_256_256_256_ForwardBackward(benchmark::State& state) {
  core::Rng rng{1};
  auto model = make_dynamic(wide_widths, rng);
  run_forward_backward(state, *model, wide_widths);
}

// The ceiling: the GEMMs an MLP of these widths performs, with nothing else.
struct GemmChain {
  GemmChain(const std::vector<Index>& widths, Index batch) {
    core::Rng rng{4};
    for (std::size_t i = 0; i + 1 < widths.size(); ++i) {
      weights.push_back(random_batch(widths[i + 1], widths[i], rng));
      weight_grads.push_back(Matrix<Scalar>::Zero(widths[i + 1], widths[i]));
    }
    for (Index width : widths) {
      activations.push_back(random_batch(width, batch, rng));
      activation_grads.push_back(random_batch(width, batch, rng));
    }
  }
  void forward() {
    for (std::size_t i = 0; i < weights.size(); ++i)
      activations[i + 1].noalias() = weights[i] * activations[i];
  }
  void backward() {
    for (std::size_t i = weights.size(); i-- > 0;) {
      weight_grads[i].noalias() += activation_grads[i + 1] * activations[i].transpose();
      activation_grads[i].noalias() = weights[i].transpose() * activation_grads[i + 1];
    }
  }
  std::vector<Matrix<Scalar>> weights, weight_grads, activations, activation_grads;
};

void run_gemm_chain(benchmark::State& state, const std::vector<Index>& widths, bool backward) {
  const Index batch = state.range(0);
  GemmChain chain(widths, batch);
  chain.forward();
  if (backward) chain.backward();
  for (auto _ : state) {
    chain.forward();
    if (backward) chain.backward();
    benchmark::DoNotOptimize(chain.activation_grads.front().data());
    benchmark::DoNotOptimize(chain.activations.back().data());
  }
  set_counters(state, widths, batch, backward ? 3.0 : 1.0);
}

void BM_EigenGemm_18_64_64_4_Forward(benchmark::State& state) {
  run_gemm_chain(state, small_widths, false);
}
void BM_EigenGemm_18_64_64_4_ForwardBackward(benchmark::State& state) {
  run_gemm_chain(state, small_widths, true);
}
void BM_EigenGemm_256_256_256_Forward(benchmark::State& state) {
  run_gemm_chain(state, wide_widths, false);
}
void BM_EigenGemm_256_256_256_ForwardBackward(benchmark::State& state) {
  run_gemm_chain(state, wide_widths, true);
}

void BM_EigenGemm_Square(benchmark::State& state) {
  const Index n = state.range(0);
  core::Rng rng{5};
  const Matrix<Scalar> a = random_batch(n, n, rng);
  const Matrix<Scalar> b = random_batch(n, n, rng);
  Matrix<Scalar> c(n, n);
  c.noalias() = a * b;
  for (auto _ : state) {
    c.noalias() = a * b;
    benchmark::DoNotOptimize(c.data());
  }
  state.counters["GFLOP/s"] = benchmark::Counter(2.0 * static_cast<double>(n * n * n) * 1e-9,
                                                 benchmark::Counter::kIsIterationInvariantRate);
}

void BM_Dense_ForwardBackward(benchmark::State& state) {
  const Index width = state.range(0), batch = state.range(1);
  core::Rng rng{6};
  nn::Dense<Scalar, Dynamic, Dynamic, nn::Tanh> layer(width, width);
  layer.init_orthogonal(rng, 1.0);
  const Matrix<Scalar> x = random_batch(width, batch, rng);
  const Matrix<Scalar> dy = random_batch(width, batch, rng);
  layer.forward(x);
  layer.backward(dy);
  for (auto _ : state) {
    benchmark::DoNotOptimize(layer.forward(x).data());
    benchmark::DoNotOptimize(layer.backward(dy).data());
  }
  set_counters(state, {width, width}, batch, 3.0);
}

void small_batches(benchmark::internal::Benchmark* b) {
  b->ArgName("batch")->Arg(1)->Arg(64)->Arg(1024)->MinWarmUpTime(0.2);
}
void wide_batches(benchmark::internal::Benchmark* b) {
  b->ArgName("batch")->Arg(4096)->MinWarmUpTime(0.5)->Unit(benchmark::kMillisecond);
}

}  // namespace

BENCHMARK(BM_Mlp_18_64_64_4_Forward)->Apply(small_batches);
BENCHMARK(BM_DynamicMlp_18_64_64_4_Forward)->Apply(small_batches);
BENCHMARK(BM_EigenGemm_18_64_64_4_Forward)->Apply(small_batches);
BENCHMARK(BM_Mlp_18_64_64_4_ForwardBackward)->Apply(small_batches);
BENCHMARK(BM_DynamicMlp_18_64_64_4_ForwardBackward)->Apply(small_batches);
BENCHMARK(BM_EigenGemm_18_64_64_4_ForwardBackward)->Apply(small_batches);
BENCHMARK(BM_DynamicMlp_256_256_256_Forward)->Apply(wide_batches);
BENCHMARK(BM_EigenGemm_256_256_256_Forward)->Apply(wide_batches);
BENCHMARK(BM_DynamicMlp_256_256_256_ForwardBackward)->Apply(wide_batches);
BENCHMARK(BM_EigenGemm_256_256_256_ForwardBackward)->Apply(wide_batches);
BENCHMARK(BM_Dense_ForwardBackward)
    ->ArgNames({"width", "batch"})
    ->ArgsProduct({{64, 128, 256}, {64, 256, 1024, 4096}})
    ->MinWarmUpTime(0.2)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_EigenGemm_Square)
    ->ArgName("n")
    ->Arg(1024)
    ->MinWarmUpTime(0.5)
    ->Unit(benchmark::kMillisecond);

int main(int argc, char** argv) {
  benchmark::AddCustomContext("eigen_threads", std::to_string(Eigen::nbThreads()));
  benchmark::AddCustomContext("eigen_simd", Eigen::SimdInstructionSetsInUse());
#ifdef NASRL_USE_BLAS
  const char* blas_threads = std::getenv("OPENBLAS_NUM_THREADS");
  if (blas_threads == nullptr || std::string(blas_threads) != "1") {
    std::fprintf(stderr, "bench_nn_blas measures one thread: run with OPENBLAS_NUM_THREADS=1\n");
    return 1;
  }
  benchmark::AddCustomContext("blas_min_multiply_adds", std::to_string(nn::blas_min_multiply_adds));
#endif
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
