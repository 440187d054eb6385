#include <catch2/catch.hpp>
#include <nasrl/core/adam.hpp>
#include <nasrl/nn/gradient_check.hpp>
#include <nasrl/nn/sequential.hpp>
#include <nasrl/nn/sparse/attention_dense.hpp>
#include <nasrl/nn/sparse/gathered_dense.hpp>
#include <nasrl/nn/sparse/masked_dense.hpp>
#include <nasrl/nn/sparse/tree_mlp.hpp>

#include "../support/layer_gradient_check.hpp"

using namespace nasrl;
using nasrl::core::Rng;

namespace {
Matrix<double> random_mask(Index rows, Index cols, std::uint64_t seed) {
  Rng rng{seed};
  Matrix<double> mask(rows, cols);
  for (Index k = 0; k < mask.size(); ++k) mask.data()[k] = rng.uniform() < 0.5 ? 1.0 : 0.0;
  mask(0, 0) = 1.0;
  return mask;
}

nn::sparse::Connectivity small_connectivity() {
  return {6, {{0, 2}, {1}, {3, 4, 5}, {0, 5}}};
}
}  // namespace

TEMPLATE_TEST_CASE("MaskedDense gradients match finite differences", "[nn_sparse][grad]",
                   nn::Identity, nn::Tanh, nn::Sigmoid) {
  Rng rng{1};
  SECTION("compile-time shape") {
    nn::sparse::MaskedDense<double, 5, 3, TestType> layer(random_mask(3, 5, 2));
    layer.init_orthogonal(rng, 1.0);
    layer.bias.value.setRandom();
    check_model(layer, 5, 3, 7, 3);
    // the masked entries get no gradient
    REQUIRE((layer.weight.grad.array() * (1 - layer.mask().array())).abs().maxCoeff() == 0.0);
  }
  SECTION("run-time shape") {
    nn::sparse::MaskedDense<double, Dynamic, Dynamic, TestType> layer(random_mask(4, 6, 4));
    layer.init_orthogonal(rng, 1.0);
    check_model(layer, 6, 4, 5, 5);
  }
}

TEMPLATE_TEST_CASE("GatheredDense gradients match finite differences", "[nn_sparse][grad]",
                   nn::Identity, nn::Tanh) {
  Rng rng{6};
  nn::sparse::GatheredDense<double, TestType> layer(small_connectivity());
  layer.init_orthogonal(rng, 1.0);
  layer.bias.value.setRandom();
  REQUIRE(layer.connections() == 8);
  check_model(layer, 6, 4, 5, 7);
}

TEST_CASE("GatheredDense computes what MaskedDense computes for the same connectivity",
          "[nn_sparse]") {
  const auto connectivity = small_connectivity();
  nn::sparse::GatheredDense<double, nn::Tanh> gathered(connectivity);
  nn::sparse::MaskedDense<double, Dynamic, Dynamic, nn::Tanh> masked(connectivity.mask<double>());
  Rng a{8}, b{8};
  gathered.init_orthogonal(a, 1.3);
  masked.init_orthogonal(b, 1.3);
  REQUIRE(gathered.dense_weight() == masked.weight.value);
  Rng rng{9};
  Matrix<double> x(6, 11), dy(4, 11);
  for (Index k = 0; k < x.size(); ++k) x.data()[k] = rng.normal();
  for (Index k = 0; k < dy.size(); ++k) dy.data()[k] = rng.normal();
  REQUIRE((gathered.forward(x) - masked.forward(x)).cwiseAbs().maxCoeff() < 1e-12);
  REQUIRE((gathered.backward(dy) - masked.backward(dy)).cwiseAbs().maxCoeff() < 1e-12);
  Matrix<double> gathered_grad = Matrix<double>::Zero(4, 6);
  const auto& grad = gathered.weight.grad;
  Index p = 0;
  for (Index j = 0; j < 4; ++j)
    for (const Index i : connectivity.unit_inputs[static_cast<std::size_t>(j)])
      gathered_grad(j, i) = grad(p++, 0);
  REQUIRE((gathered_grad - masked.weight.grad).cwiseAbs().maxCoeff() < 1e-12);
}

TEST_CASE("masked weights stay exactly zero through Adam steps", "[nn_sparse]") {
  const Matrix<double> mask = random_mask(8, 10, 11);
  nn::sparse::MaskedDense<float, 10, 8, nn::Tanh> layer(mask);
  Rng rng{12};
  layer.init_orthogonal(rng, 1.0);
  const Matrix<float> initial = layer.weight.value;
  core::Adam adam({.learning_rate = 1e-2, .weight_decay = 0.01});
  Matrix<float> x(10, 16), target(8, 16);
  for (Index k = 0; k < x.size(); ++k) x.data()[k] = static_cast<float>(rng.normal());
  for (Index k = 0; k < target.size(); ++k) target.data()[k] = static_cast<float>(rng.normal());
  for (int step = 0; step < 50; ++step) {
    core::zero_grad(layer);
    const Matrix<float> error = layer.forward(x) - target;
    layer.backward(error);
    core::clip_grad_norm(0.5, layer);
    adam.step(layer);
  }
  const auto off = (1.0f - layer.mask().array());
  REQUIRE((layer.weight.value.array() * off).abs().maxCoeff() == 0.0f);
  // the unmasked weights did train
  REQUIRE((layer.weight.value - initial).cwiseAbs().maxCoeff() > 1e-2f);
  // apply_mask re-establishes the zeros after an outside write
  layer.weight.value.setConstant(1.0f);
  layer.apply_mask();
  REQUIRE(layer.weight.value.cast<double>() == mask);
}

TEST_CASE("MaskedDense rejects masks that are not binary or mis-shaped", "[nn_sparse]") {
  Matrix<double> bad = Matrix<double>::Ones(2, 3);
  bad(1, 2) = 0.5;
  REQUIRE_THROWS_WITH(nn::sparse::MaskedDense<double>(bad),
                      Catch::Contains("mask(1, 2) = 0.5, expected 0 or 1"));
  REQUIRE_THROWS_AS((nn::sparse::MaskedDense<double, 4, 2>(Matrix<double>::Ones(2, 3))),
                    nasrl::Error);
}

TEST_CASE("SoftmaxAttentionDense starts with attention k / inputs and passes the gradient check",
          "[nn_sparse][grad]") {
  nn::sparse::SoftmaxAttention attention{.expected_inputs = 2.0, .temperature = 0.5};
  nn::sparse::SoftmaxAttentionDense<double, 5, 4, nn::Tanh> layer(attention);
  Rng rng{13};
  layer.init_orthogonal(rng, 1.0);
  REQUIRE(layer.attention_logits().value.cwiseAbs().maxCoeff() == 0.0);
  REQUIRE((layer.attention().array() - 2.0 / 5.0).abs().maxCoeff() < 1e-15);
  // each unit's attention sums to k
  for (Index k = 0; k < layer.attention_logits().size(); ++k)
    layer.attention_logits().value.data()[k] = rng.normal();
  REQUIRE((layer.attention().rowwise().sum().array() - 2.0).abs().maxCoeff() < 1e-12);
  check_model(layer, 5, 4, 6, 14);

  nn::sparse::SoftmaxAttentionDense<double> dynamic(7, 3, {.expected_inputs = 3.0});
  dynamic.init_orthogonal(rng, 1.0);
  for (Index k = 0; k < dynamic.attention_logits().size(); ++k)
    dynamic.attention_logits().value.data()[k] = rng.normal();
  check_model(dynamic, 7, 3, 4, 15);
}

TEST_CASE("RemoidAttentionDense starts at attention 0.5 and passes the gradient check",
          "[nn_sparse][grad]") {
  nn::sparse::RemoidAttentionDense<double, 6, 3, nn::Tanh> layer({.slope = 4.0});
  Rng rng{16};
  layer.init_orthogonal(rng, 1.0);
  REQUIRE((layer.attention_logits().value.array() == 0.125).all());
  REQUIRE((layer.attention().array() == 0.5).all());
  // logits spread over the ramp and both flat parts (none within 1e-3 of a kink)
  for (Index k = 0; k < layer.attention_logits().size(); ++k) {
    double logit = rng.uniform(-0.2, 0.45);
    if (std::abs(logit) < 1e-3 || std::abs(logit - 0.25) < 1e-3) logit += 0.01;
    layer.attention_logits().value.data()[k] = logit;
  }
  const Eigen::ArrayXXd a = layer.attention().array();
  REQUIRE(((a == 0.0).any() && (a == 1.0).any() && (a > 0.0 && a < 1.0).any()));
  check_model(layer, 6, 3, 5, 17);
}

TEST_CASE("attention layers reject bad hyperparameters", "[nn_sparse]") {
  REQUIRE_THROWS_WITH(nn::sparse::SoftmaxAttentionDense<double>(3, 2, {.temperature = 0.0}),
                      Catch::Contains("temperature = 0"));
  REQUIRE_THROWS_WITH(nn::sparse::RemoidAttentionDense<double>(3, 2, {.slope = -1.0}),
                      Catch::Contains("slope = -1"));
}

TEST_CASE("sparse layers compose with Sequential and train with Adam", "[nn_sparse][grad]") {
  Rng rng{18};
  nn::Sequential<nn::sparse::MaskedDense<double, 4, 6, nn::Tanh>,
                 nn::sparse::SoftmaxAttentionDense<double, 6, 5, nn::Tanh>,
                 nn::sparse::RemoidAttentionDense<double, 5, 2>>
      net(nn::sparse::MaskedDense<double, 4, 6, nn::Tanh>(random_mask(6, 4, 19)),
          nn::sparse::SoftmaxAttentionDense<double, 6, 5, nn::Tanh>({.expected_inputs = 2.0}),
          nn::sparse::RemoidAttentionDense<double, 5, 2>({.slope = 2.0}));
  net.layer<0>().init_orthogonal(rng, 1.0);
  net.layer<1>().init_orthogonal(rng, 1.0);
  net.layer<2>().init_orthogonal(rng, 1.0);
  check_model(net, 4, 2, 5, 20);
}

TEST_CASE("TreeMlp passes the gradient check with gathered and masked hidden layers",
          "[nn_sparse][grad]") {
  const auto tree = nn::sparse::binary_tree(6, {2, 3}, 2);
  Rng a{21}, b{21};
  nn::sparse::TreeMlp<double, nn::Tanh, nn::sparse::GatheredDense<double, nn::Tanh>> gathered(tree,
                                                                                              2);
  nn::sparse::TreeMlp<double, nn::Tanh, nn::sparse::MaskedDense<double, Dynamic, Dynamic, nn::Tanh>>
      masked(tree, 2);
  gathered.init_orthogonal(a, 1.0, 1.0);
  masked.init_orthogonal(b, 1.0, 1.0);
  check_model(gathered, 6, 2, 4, 22);
  check_model(masked, 6, 2, 4, 22);
  Matrix<double> x = Matrix<double>::Random(6, 3);
  REQUIRE((gathered.forward(x) - masked.forward(x)).cwiseAbs().maxCoeff() < 1e-12);
  REQUIRE(gathered.connections() == masked.connections());
  REQUIRE(gathered.connections() == 6 * 2 + 6 * 3 + 6 * 2);
}
