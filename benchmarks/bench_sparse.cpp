// Sparse layers (issue 8), single-threaded, float, tanh: forward+backward at batch 2048 of each
// sparse layer type (masked and gathered tree layers, softmax and remoid attention, an
// L1-penalised dense layer) against the dense layer of the same shape, and of the seed's
// binary-tree policy body (14 -> 70 -> 70 -> 70 -> 4) stored as masked layers and as gathered
// compact weights against the dense 14 -> 64 -> 64 -> 4 MLP. Compare the ratios within one run
// only.

#include <benchmark/benchmark.h>

#include <Eigen/Core>
#include <vector>

#include "nasrl/core/rng.hpp"
#include "nasrl/nn/dense.hpp"
#include "nasrl/nn/dynamic_mlp.hpp"
#include "nasrl/nn/sparse/attention_dense.hpp"
#include "nasrl/nn/sparse/connectivity.hpp"
#include "nasrl/nn/sparse/gathered_dense.hpp"
#include "nasrl/nn/sparse/l1_penalized.hpp"
#include "nasrl/nn/sparse/masked_dense.hpp"
#include "nasrl/nn/sparse/tree_mlp.hpp"

using namespace nasrl;

namespace {

using Scalar = float;
using Act = nn::Tanh;
constexpr Index batch = 2048;

Matrix<Scalar> random_batch(Index rows, Index columns, core::Rng& rng) {
  Matrix<Scalar> m(rows, columns);
  for (Index k = 0; k < m.size(); ++k) m.data()[k] = static_cast<Scalar>(rng.normal());
  return m;
}

// Layer 0 (14 -> 70, pairs) or 1 (70 -> 70, units i and i + 10) of the seed's tree.
nn::sparse::Connectivity tree_layer(int index) {
  return nn::sparse::binary_tree(14, {2, 2, 2}, 10)[static_cast<std::size_t>(index)];
}

template <class Model>
void run_forward_backward(benchmark::State& state, Model& model, Index inputs, Index outputs,
                          Index columns) {
  core::Rng rng{1};
  const Matrix<Scalar> x = random_batch(inputs, columns, rng);
  const Matrix<Scalar> dy = random_batch(outputs, columns, rng);
  model.forward(x);
  model.backward(dy);  // sizes every workspace before timing
  for (auto _ : state) {
    benchmark::DoNotOptimize(model.forward(x).data());
    benchmark::DoNotOptimize(model.backward(dy).data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * columns);
}

template <class Model>
void run_forward(benchmark::State& state, Model& model, Index inputs, Index columns) {
  core::Rng rng{1};
  const Matrix<Scalar> x = random_batch(inputs, columns, rng);
  model.forward(x);
  for (auto _ : state) {
    benchmark::DoNotOptimize(model.forward(x).data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * columns);
}

// --- one layer, forward + backward, batch 2048 ----------------------------------------------

void BM_Layer_Dense(benchmark::State& state) {
  const Index in = state.range(0), out = state.range(1);
  nn::Dense<Scalar, Dynamic, Dynamic, Act> layer(in, out);
  core::Rng rng{2};
  layer.init_orthogonal(rng, 1.0);
  run_forward_backward(state, layer, in, out, batch);
}
BENCHMARK(BM_Layer_Dense)->Args({14, 70})->Args({70, 70})->Args({64, 64});

void BM_Layer_MaskedTree(benchmark::State& state) {
  const auto connectivity = tree_layer(static_cast<int>(state.range(0)));
  nn::sparse::MaskedDense<Scalar, Dynamic, Dynamic, Act> layer(connectivity.mask<Scalar>());
  core::Rng rng{2};
  layer.init_orthogonal(rng, 1.0);
  run_forward_backward(state, layer, connectivity.inputs, connectivity.outputs(), batch);
}
BENCHMARK(BM_Layer_MaskedTree)->Arg(0)->Arg(1);

void BM_Layer_GatheredTree(benchmark::State& state) {
  const auto connectivity = tree_layer(static_cast<int>(state.range(0)));
  nn::sparse::GatheredDense<Scalar, Act> layer(connectivity);
  core::Rng rng{2};
  layer.init_orthogonal(rng, 1.0);
  run_forward_backward(state, layer, connectivity.inputs, connectivity.outputs(), batch);
}
BENCHMARK(BM_Layer_GatheredTree)->Arg(0)->Arg(1);

void BM_Layer_SoftmaxAttention(benchmark::State& state) {
  nn::sparse::SoftmaxAttentionDense<Scalar, Dynamic, Dynamic, Act> layer(
      64, 64, {.expected_inputs = 4.0, .temperature = 0.5});
  core::Rng rng{2};
  layer.init_orthogonal(rng, 1.0);
  run_forward_backward(state, layer, 64, 64, batch);
}
BENCHMARK(BM_Layer_SoftmaxAttention);

void BM_Layer_RemoidAttention(benchmark::State& state) {
  nn::sparse::RemoidAttentionDense<Scalar, Dynamic, Dynamic, Act> layer(64, 64, {.slope = 2.0});
  core::Rng rng{2};
  layer.init_orthogonal(rng, 1.0);
  run_forward_backward(state, layer, 64, 64, batch);
}
BENCHMARK(BM_Layer_RemoidAttention);

// The penalty's sign pass over the weights, once per backward, on top of the dense layer.
using DenseLayer = nn::Dense<Scalar, Dynamic, Dynamic, Act>;
struct OwnWeight {
  template <class F>
  void operator()(DenseLayer& layer, F&& f) const {
    f(layer.weight);
  }
};

void BM_Layer_L1Dense(benchmark::State& state) {
  DenseLayer dense(64, 64);
  core::Rng rng{2};
  dense.init_orthogonal(rng, 1.0);
  nn::sparse::L1Penalized<DenseLayer, OwnWeight> layer(std::move(dense), 1e-4);
  run_forward_backward(state, layer, 64, 64, batch);
}
BENCHMARK(BM_Layer_L1Dense);

// --- the whole policy body ------------------------------------------------------------------

void BM_Net_DenseMlp(benchmark::State& state) {
  nn::DynamicMlp<Scalar, Act> mlp(14, {64, 64}, 4);
  core::Rng rng{3};
  mlp.init_orthogonal(rng, 1.0, 0.01);
  if (state.range(0) == 1)
    run_forward_backward(state, mlp, 14, 4, state.range(1));
  else
    run_forward(state, mlp, 14, state.range(1));
}

template <class Hidden>
void BM_Net_Tree(benchmark::State& state) {
  nn::sparse::TreeMlp<Scalar, Act, Hidden> tree(nn::sparse::binary_tree(14, {2, 2, 2}, 10), 4);
  core::Rng rng{3};
  tree.init_orthogonal(rng, 1.0, 0.01);
  if (state.range(0) == 1)
    run_forward_backward(state, tree, 14, 4, state.range(1));
  else
    run_forward(state, tree, 14, state.range(1));
}

// Args: {with backward, batch}.
#define NET_ARGS ArgNames({"backward", "batch"})->Args({1, batch})->Args({0, batch})->Args({0, 1})
BENCHMARK(BM_Net_DenseMlp)->NET_ARGS;
BENCHMARK_TEMPLATE(BM_Net_Tree, nn::sparse::MaskedDense<Scalar, Dynamic, Dynamic, Act>)->NET_ARGS;
BENCHMARK_TEMPLATE(BM_Net_Tree, nn::sparse::GatheredDense<Scalar, Act>)->NET_ARGS;

}  // namespace

BENCHMARK_MAIN();
