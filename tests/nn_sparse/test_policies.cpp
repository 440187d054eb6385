#include <catch2/catch.hpp>
#include <nasrl/core/adam.hpp>
#include <nasrl/core/rng.hpp>
#include <nasrl/nn/dynamic_mlp.hpp>
#include <nasrl/nn/gradient_check.hpp>
#include <nasrl/nn/sparse/attention_dense.hpp>
#include <nasrl/nn/sparse/l1_penalized.hpp>
#include <nasrl/nn/sparse/stacked_mlp.hpp>
#include <vector>

#include "../support/layer_gradient_check.hpp"

using namespace nasrl;
using nasrl::core::Rng;

namespace {
using TanhMlp = nn::DynamicMlp<double, nn::Tanh>;

Matrix<double> normal_matrix(Index rows, Index cols, Rng& rng) {
  Matrix<double> m(rows, cols);
  for (Index k = 0; k < m.size(); ++k) m.data()[k] = rng.normal();
  return m;
}
}  // namespace

TEST_CASE("L1Penalized: gradient of loss + lambda * sum |w| over the chosen layers",
          "[nn_sparse][grad]") {
  Rng rng{31};
  TanhMlp mlp(5, {6, 4}, 3);
  mlp.init_orthogonal(rng, 1.0, 1.0);
  const double lambda = 0.3;  // large, so that a missing or doubled penalty fails the check
  nn::sparse::L1Penalized<TanhMlp> policy(mlp, lambda, nn::sparse::LayerWeights{{0, 1}});
  const Matrix<double> x = normal_matrix(5, 7, rng);
  const Matrix<double> c = normal_matrix(3, 7, rng);
  const double penalty = lambda * (policy.model().weight(0).value.cwiseAbs().sum() +
                                   policy.model().weight(1).value.cwiseAbs().sum());
  REQUIRE(policy.penalty() == Approx(penalty));
  auto loss = [&] { return (policy.forward(x).array() * c.array()).sum() + policy.penalty(); };
  auto backward = [&] { policy.backward(c); };
  const auto result = nn::check_param_gradients(policy, loss, backward);
  INFO(result.worst);
  REQUIRE(result.entries == core::num_params(policy));
  REQUIRE(result.passed(1e-6));
  // the input gradient is the model's: the penalty does not depend on x
  core::zero_grad(policy);
  policy.forward(x);
  const Matrix<double> dx = policy.backward(c);
  mlp.forward(x);
  REQUIRE((dx - mlp.backward(c)).cwiseAbs().maxCoeff() == 0.0);
  REQUIRE(policy.hidden_widths() == std::vector<Index>{6, 4});
}

TEST_CASE("L1Penalized adds the penalty gradient once per backward call and only to its layers",
          "[nn_sparse]") {
  Rng rng{32};
  TanhMlp mlp(4, {5}, 2);
  mlp.init_orthogonal(rng, 1.0, 1.0);
  mlp.weight(0).value(0, 0) = 0.0;  // sign(0) = 0: no push at exactly zero
  nn::sparse::L1Penalized<TanhMlp> policy(mlp, 0.25, nn::sparse::LayerWeights{{0}});
  const Matrix<double> x = normal_matrix(4, 3, rng);
  const Matrix<double> zero_dy = Matrix<double>::Zero(2, 3);
  core::zero_grad(policy);
  policy.forward(x);
  policy.backward(zero_dy);
  const Matrix<double> expected = 0.25 * policy.model().weight(0).value.array().sign().matrix();
  REQUIRE(policy.model().weight(0).grad == expected);
  REQUIRE(policy.model().weight(0).grad(0, 0) == 0.0);
  REQUIRE(policy.model().weight(1).grad.cwiseAbs().maxCoeff() == 0.0);  // output layer: not chosen
  REQUIRE(policy.model().bias(0).grad.cwiseAbs().maxCoeff() == 0.0);
  policy.forward(x);
  policy.backward(zero_dy);  // a second minibatch without zeroing: twice the penalty gradient
  REQUIRE(policy.model().weight(0).grad == 2.0 * expected);
}

TEST_CASE("L1Penalized drives the chosen weights towards zero under Adam", "[nn_sparse]") {
  Rng rng{33};
  nn::DynamicMlp<float, nn::Tanh> mlp(6, {8}, 2);
  mlp.init_orthogonal(rng, 1.0, 1.0);
  nn::sparse::L1Penalized<nn::DynamicMlp<float, nn::Tanh>> policy(mlp, 0.05,
                                                                  nn::sparse::LayerWeights{{0}});
  const double start = policy.penalty();
  core::Adam adam({.learning_rate = 1e-2});
  const Matrix<float> x = normal_matrix(6, 16, rng).cast<float>();
  for (int step = 0; step < 100; ++step) {
    core::zero_grad(policy);
    policy.forward(x);
    policy.backward(Matrix<float>::Zero(2, 16));  // the penalty is the whole objective
    adam.step(policy);
  }
  REQUIRE(policy.penalty() < 0.2 * start);
  using FloatPolicy = nn::sparse::L1Penalized<nn::DynamicMlp<float, nn::Tanh>>;
  REQUIRE_THROWS_WITH(FloatPolicy(mlp, -1.0), Catch::Contains("lambda = -1"));
}

TEST_CASE("StackedMlp of attention layers passes the gradient check", "[nn_sparse][grad]") {
  Rng rng{34};
  SECTION("softmax") {
    using Hidden = nn::sparse::SoftmaxAttentionDense<double, Dynamic, Dynamic, nn::Tanh>;
    std::vector<Hidden> hidden;
    hidden.emplace_back(5, 6,
                        nn::sparse::SoftmaxAttention{.expected_inputs = 2, .temperature = 0.5});
    hidden.emplace_back(6, 4,
                        nn::sparse::SoftmaxAttention{.expected_inputs = 2, .temperature = 0.5});
    nn::sparse::StackedMlp<double, Hidden> net(std::move(hidden), 3);
    net.init_orthogonal(rng, 1.0, 1.0);
    // move A_w off its all-zero start so the softmax Jacobian is not the symmetric special case
    for (std::size_t l = 0; l < net.num_hidden(); ++l)
      net.hidden(l).attention_logits().value =
          normal_matrix(net.hidden(l).output_size(), net.hidden(l).input_size(), rng);
    REQUIRE(net.hidden_widths() == std::vector<Index>{6, 4});
    check_model(net, 5, 3, 6, 35);
  }
  SECTION("remoid") {
    using Hidden = nn::sparse::RemoidAttentionDense<double, Dynamic, Dynamic, nn::Tanh>;
    std::vector<Hidden> hidden;
    hidden.emplace_back(5, 6, nn::sparse::RemoidAttention{.slope = 2.0});
    hidden.emplace_back(6, 4, nn::sparse::RemoidAttention{.slope = 2.0});
    nn::sparse::StackedMlp<double, Hidden> net(std::move(hidden), 3);
    net.init_orthogonal(rng, 1.0, 1.0);
    check_model(net, 5, 3, 6, 36);
  }
}

TEST_CASE("StackedMlp rejects layers that do not connect", "[nn_sparse]") {
  using Hidden = nn::sparse::RemoidAttentionDense<float, Dynamic, Dynamic, nn::Tanh>;
  std::vector<Hidden> hidden;
  hidden.emplace_back(5, 6);
  hidden.emplace_back(7, 4);
  REQUIRE_THROWS_WITH((nn::sparse::StackedMlp<float, Hidden>(std::move(hidden), 2)),
                      Catch::Contains("layer 1 reads 7 inputs but layer 0 has 6 units"));
  REQUIRE_THROWS_WITH((nn::sparse::StackedMlp<float, Hidden>({}, 2)),
                      Catch::Contains("no hidden layer"));
}
