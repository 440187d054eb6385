// Proves that MLP forward + backward, and the GHN's batched estimate + backward of a HyperPPO
// minibatch, allocate nothing once the workspaces exist for a batch size. Two counters: a replaced
// global operator new (std containers) and Eigen's own EIGEN_RUNTIME_NO_MALLOC hook (Eigen
// allocates with std::malloc, not operator new), whose assertion is redirected here to a counter
// instead of aborting.
#include <atomic>

namespace {
std::atomic<long> eigen_mallocs_while_forbidden{0};
}  // namespace

#define EIGEN_RUNTIME_NO_MALLOC
#define eigen_assert(condition)                        \
  do {                                                 \
    if (!(condition)) ++eigen_mallocs_while_forbidden; \
  } while (false)

#include <catch2/catch.hpp>
#include <nasrl/ghn/graph_hypernetwork.hpp>
#include <nasrl/nn/dynamic_mlp.hpp>
#include <nasrl/nn/mlp.hpp>

#include "../support/counting_new.hpp"

using namespace nasrl;

namespace {
struct Allocations {
  long operator_new = 0;
  long eigen = 0;
};

template <class Model>
Allocations steady_state_allocations(Model& model, Index in, Index out, Index batch) {
  const Matrix<float> x = Matrix<float>::Random(in, batch);
  const Matrix<float> dy = Matrix<float>::Random(out, batch);
  model.forward(x);  // warm-up sizes the workspaces
  model.backward(dy);
  const long new_before = operator_new_calls.load();
  const long eigen_before = eigen_mallocs_while_forbidden.load();
  Eigen::internal::set_is_malloc_allowed(false);
  for (int i = 0; i < 10; ++i) {
    model.forward(x);
    model.backward(dy);
  }
  Eigen::internal::set_is_malloc_allowed(true);
  return {operator_new_calls.load() - new_before,
          eigen_mallocs_while_forbidden.load() - eigen_before};
}
}  // namespace

TEST_CASE("both counters see allocations", "[alloc]") {
  const long new_before = operator_new_calls.load();
  int* volatile boxed = new int(3);
  delete boxed;
  REQUIRE(operator_new_calls.load() > new_before);
  const long eigen_before = eigen_mallocs_while_forbidden.load();
  Eigen::internal::set_is_malloc_allowed(false);
  Matrix<float> m(100, 100);
  Eigen::internal::set_is_malloc_allowed(true);
  REQUIRE(eigen_mallocs_while_forbidden.load() > eigen_before);
}

TEST_CASE("compile-time Mlp forward+backward allocates nothing after warm-up", "[alloc]") {
  core::Rng rng{1};
  nn::Mlp<float, nn::Tanh, 18, 64, 64, 4> mlp;
  mlp.init_orthogonal(rng, 1.4, 0.01);
  const auto counts = steady_state_allocations(mlp, 18, 4, 64);
  REQUIRE(counts.operator_new == 0);
  REQUIRE(counts.eigen == 0);
}

TEST_CASE("DynamicMlp forward+backward allocates nothing after warm-up", "[alloc]") {
  core::Rng rng{2};
  nn::DynamicMlp<float, nn::Relu> mlp(18, {128, 32, 32}, 4);
  mlp.init_orthogonal(rng, 1.4, 0.01);
  const auto counts = steady_state_allocations(mlp, 18, 4, 256);
  REQUIRE(counts.operator_new == 0);
  REQUIRE(counts.eigen == 0);
}

TEST_CASE("GHN batched estimate and backward allocate nothing after warm-up", "[alloc]") {
  using Ghn = ghn::GraphHyperNetwork<float>;
  core::Rng rng{3};
  Ghn ghn(18, 4, rng);
  const std::vector<arch::Architecture> archs{arch::Architecture{64, 64}, arch::Architecture{4},
                                              arch::Architecture{256, 8, 32, 16},
                                              arch::Architecture{32, 128}};
  std::vector<Ghn::EstimateCache> caches(archs.size());
  std::vector<Ghn::Policy> policies;
  for (const auto& arch : archs) policies.push_back(ghn.make_policy(arch));
  std::vector<float> factored;
  auto minibatch = [&] {
    ghn.estimate_batch(archs, caches, policies);
    for (auto& policy : policies)
      for (std::size_t l = 0; l < policy.num_layers(); ++l) {
        policy.weight(l).grad.setConstant(0.01f);
        policy.bias(l).grad.setConstant(0.01f);
      }
    ghn.backward_batch(caches, policies);
    factored.clear();
    ghn.backward_batch(caches, policies, &factored);
  };
  minibatch();  // warm-up sizes the caches, scratch and the factored buffer
  const long new_before = operator_new_calls.load();
  const long eigen_before = eigen_mallocs_while_forbidden.load();
  Eigen::internal::set_is_malloc_allowed(false);
  for (int i = 0; i < 3; ++i) minibatch();
  Eigen::internal::set_is_malloc_allowed(true);
  CHECK(operator_new_calls.load() - new_before == 0);
  CHECK(eigen_mallocs_while_forbidden.load() - eigen_before == 0);
}
