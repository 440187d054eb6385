// The dense layer's products through the BLAS (nasrl::blas, every product: this module is built
// with NASRL_BLAS_MIN_MULTIPLY_ADDS=0).
#include <catch2/catch.hpp>
#include <nasrl/nn/dense.hpp>
#include <nasrl/nn/dynamic_mlp.hpp>

#include "../support/layer_gradient_check.hpp"

using namespace nasrl;

static_assert(nn::blas_min_multiply_adds == 0, "this module must send every product to the BLAS");

TEST_CASE("Dense through the BLAS passes the finite-difference check", "[nn][blas][grad]") {
  core::Rng rng{21};
  nn::Dense<double, Dynamic, Dynamic, nn::Tanh> layer(7, 5);
  layer.init_fan_in_uniform(rng);
  check_model(layer, 7, 5, 6, 3);
}

TEST_CASE("Dense through the BLAS computes the products Eigen computes", "[nn][blas]") {
  core::Rng rng{22};
  nn::Dense<float, Dynamic, Dynamic, nn::Identity> layer(33, 17);
  layer.init_fan_in_uniform(rng);
  layer.bias.value.setRandom();
  const Matrix<float> x = Matrix<float>::Random(33, 45);
  const Matrix<float> dy = Matrix<float>::Random(17, 45);
  const Matrix<float> y = layer.forward(x);
  const Matrix<float> dx = layer.backward(dy);
  const Matrix<float> expected_y = (layer.weight.value * x).colwise() + layer.bias.value.col(0);
  const Matrix<float> expected_dx = layer.weight.value.transpose() * dy;
  const Matrix<float> expected_dw = dy * x.transpose();
  CHECK((y - expected_y).cwiseAbs().maxCoeff() < 1e-5f);
  CHECK((dx - expected_dx).cwiseAbs().maxCoeff() < 1e-5f);
  CHECK((layer.weight.grad - expected_dw).cwiseAbs().maxCoeff() < 1e-4f);
  layer.backward(dy);  // gradients accumulate
  CHECK((layer.weight.grad - 2.0f * expected_dw).cwiseAbs().maxCoeff() < 2e-4f);
}

TEST_CASE("A DynamicMlp through the BLAS passes the finite-difference check", "[nn][blas][grad]") {
  core::Rng rng{23};
  nn::DynamicMlp<double, nn::Tanh> mlp(6, {9, 8}, 3);
  mlp.init_orthogonal(rng, 1.0, 1.0);
  check_model(mlp, 6, 3, 5, 4);
}
