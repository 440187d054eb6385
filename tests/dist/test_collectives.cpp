#include <catch2/catch.hpp>
#include <stdexcept>

#include "../support/mpi_world.hpp"
#include "nasrl/core/communicator.hpp"
#include "nasrl/core/rng.hpp"
#include "nasrl/nn/mlp.hpp"
#include "nasrl/rl/running_norm.hpp"

using namespace nasrl;

namespace {

using Model = nn::Mlp<double, nn::Tanh, 5, 16, 3>;

Model make_model(std::uint64_t seed) {
  Model model;
  core::Rng rng(seed);
  model.init_orthogonal(rng, 1.0, 1.0);
  return model;
}

// Gradient of 0.5 * mean over the columns of |model(x) - y|^2.
void accumulate_mse_gradient(Model& model, const Batch<double, 5>& x, const Batch<double, 3>& y) {
  const Batch<double, 3> residual = model.forward(x) - y;
  model.backward(residual / static_cast<double>(x.cols()));
}

}  // namespace

TEST_CASE("averaged gradients over ranks equal the gradient of the concatenated batch", "[dist]") {
  auto& comm = world();
  constexpr Index per_rank = 8;
  const Index total = per_rank * comm.size();
  core::Rng data_rng(21);
  Batch<double, 5> x(5, total);
  Batch<double, 3> y(3, total);
  for (Index k = 0; k < x.size(); ++k) x.data()[k] = data_rng.normal();
  for (Index k = 0; k < y.size(); ++k) y.data()[k] = data_rng.normal();

  Model local = make_model(5);
  core::zero_grad(local);
  const Index begin = per_rank * comm.rank();
  accumulate_mse_gradient(local, x.middleCols(begin, per_rank), y.middleCols(begin, per_rank));
  core::GradientAverager<double> averager;
  averager.average(comm, local);

  Model whole = make_model(5);
  core::zero_grad(whole);
  accumulate_mse_gradient(whole, x, y);

  double worst = 0.0;
  std::vector<Eigen::MatrixXd> expected;
  whole.visit_params([&](auto& param) { expected.emplace_back(param.grad); });
  std::size_t k = 0;
  local.visit_params([&](auto& param) {
    const Eigen::MatrixXd difference = param.grad - expected[k];
    worst = std::max(worst, difference.cwiseAbs().maxCoeff() /
                                std::max(1e-12, expected[k].cwiseAbs().maxCoeff()));
    ++k;
  });
  CHECK(worst < 1e-6);
  if (comm.size() > 1)
    CHECK(averager.values_per_call() == static_cast<std::size_t>(core::num_params(local)));
}

TEST_CASE("broadcast_params gives every rank the root's parameter values", "[dist]") {
  auto& comm = world();
  Model model = make_model(100 + static_cast<std::uint64_t>(comm.rank()));
  core::broadcast_params(comm, 0, model);
  Model root = make_model(100);
  std::vector<Eigen::MatrixXd> expected;
  root.visit_params([&](auto& param) { expected.emplace_back(param.value); });
  std::size_t k = 0;
  model.visit_params([&](auto& param) { CHECK(param.value == expected[k++]); });
}

TEST_CASE("RunningNorm merged across ranks equals one update with the concatenated batches",
          "[dist]") {
  auto& comm = world();
  core::Rng rng(8);
  std::vector<Matrix<double, 4, Dynamic>> batches;
  for (int r = 0; r < comm.size(); ++r) {
    Matrix<double, 4, Dynamic> batch(4, 6 + 3 * r);  // ranks may hold different counts
    for (Index k = 0; k < batch.size(); ++k) batch.data()[k] = rng.normal(2.0, 3.0);
    batches.push_back(batch);
  }
  rl::RunningNorm<4> merged;
  rl::RunningNorm<4> reference;
  for (int step = 0; step < 3; ++step) {
    merged.update(batches[static_cast<std::size_t>(comm.rank())], comm);
    Index columns = 0;
    for (const auto& b : batches) columns += b.cols();
    Matrix<double, 4, Dynamic> all(4, columns);
    Index offset = 0;
    for (const auto& b : batches) {
      all.middleCols(offset, b.cols()) = b;
      offset += b.cols();
    }
    reference.update(all);
  }
  CHECK(merged.count() == reference.count());
  CHECK((merged.mean() - reference.mean()).cwiseAbs().maxCoeff() < 1e-12);
  CHECK((merged.variance() - reference.variance()).cwiseAbs().maxCoeff() < 1e-10);
}

TEST_CASE("assign_merged gives every rank the base plus all ranks' statistics", "[dist]") {
  auto& comm = world();
  core::Rng rng(12);
  Matrix<double, 3, Dynamic> first(3, 10);
  for (Index k = 0; k < first.size(); ++k) first.data()[k] = rng.normal(-1.0, 2.0);
  std::vector<Matrix<double, 3, Dynamic>> per_rank;
  for (int r = 0; r < comm.size(); ++r) {
    Matrix<double, 3, Dynamic> batch(3, 4 + r);
    for (Index k = 0; k < batch.size(); ++k) batch.data()[k] = rng.normal(1.0, 0.5);
    per_rank.push_back(batch);
  }
  rl::RunningNorm<3> base;
  base.update(first);
  rl::RunningNorm<3> local;
  local.update(per_rank[static_cast<std::size_t>(comm.rank())]);
  rl::RunningNorm<3> merged;
  merged.assign_merged(base, local, comm);
  rl::RunningNorm<3> reference = base;
  for (const auto& batch : per_rank) reference.update(batch);
  CHECK(merged.count() == reference.count());
  CHECK((merged.mean() - reference.mean()).cwiseAbs().maxCoeff() < 1e-12);
  CHECK((merged.variance() - reference.variance()).cwiseAbs().maxCoeff() < 1e-10);
}

TEST_CASE("allgather of texts returns every rank's text in rank order", "[dist]") {
  auto& comm = world();
  const auto parts = comm.allgather(std::string(static_cast<std::size_t>(comm.rank()), 'x') +
                                    std::to_string(comm.rank()));
  REQUIRE(parts.size() == static_cast<std::size_t>(comm.size()));
  for (int r = 0; r < comm.size(); ++r)
    CHECK(parts[static_cast<std::size_t>(r)] ==
          std::string(static_cast<std::size_t>(r), 'x') + std::to_string(r));
}

// Run on its own (tests/dist/CMakeLists.txt): the last rank throws while the others wait in a
// barrier; the job must end with the message instead of hanging.
TEST_CASE("an exception on one rank aborts the whole job with its message", "[.abort]") {
  auto& comm = world();
  dist::run_or_abort(comm, [&] {
    if (comm.rank() == comm.size() - 1) throw std::runtime_error("deliberate failure for the test");
    comm.barrier();
    return 0;
  });
  FAIL("run_or_abort returned although a rank threw");
}
