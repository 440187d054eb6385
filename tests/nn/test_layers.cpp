#include <catch2/catch.hpp>
#include <nasrl/nn/activation_layer.hpp>
#include <nasrl/nn/dense.hpp>
#include <nasrl/nn/dynamic_mlp.hpp>
#include <nasrl/nn/gradient_check.hpp>
#include <nasrl/nn/linear_relu.hpp>
#include <nasrl/nn/mlp.hpp>
#include <nasrl/nn/sequential.hpp>

#include "../support/layer_gradient_check.hpp"

using namespace nasrl;
using nasrl::core::Rng;

TEMPLATE_TEST_CASE("Dense gradients match finite differences for every activation", "[nn][grad]",
                   nn::Identity, nn::Relu, nn::Tanh, nn::Elu, nn::Sigmoid) {
  Rng rng{10};
  SECTION("compile-time shape") {
    nn::Dense<double, 5, 3, TestType> layer;
    layer.init_orthogonal(rng, 1.0);
    layer.bias.value.setRandom();
    check_model(layer, 5, 3, 7, 1);
  }
  SECTION("run-time shape") {
    nn::Dense<double, Dynamic, Dynamic, TestType> layer(6, 4);
    layer.init_fan_in_uniform(rng);
    check_model(layer, 6, 4, 3, 2);
  }
}

namespace {
// A weight map a user might write: the layer applies s W (a fixed scale on the stored weights).
struct ScaledWeightMap {
  static constexpr const char* layer_name = "ScaledDense";
  explicit ScaledWeightMap(double s) : scale(s) {}
  double scale;
  Matrix<double> effective;
  std::pair<Index, Index> resize(Index outputs, Index inputs) const { return {outputs, inputs}; }
  void init_orthogonal(core::Param<double>& weight, Rng& rng, double gain) const {
    core::init_orthogonal(weight.value, rng, gain);
  }
  void prepare(const core::Param<double>& weight) { effective = scale * weight.value; }
  template <class Out, class In>
  void add_product(const core::Param<double>& /*weight*/, Out& out, const In& x) const {
    out.noalias() += effective * x;
  }
  template <class Dz, class In, class Dx>
  void backward(core::Param<double>& weight, const Dz& dz, const In& x, Dx& dx) const {
    weight.grad.noalias() += scale * dz * x.transpose();
    dx.noalias() = effective.transpose() * dz;
  }
  template <class F>
  void visit_params(F&& /*f*/) {}
};
}  // namespace

TEST_CASE("Dense takes a user's weight map: the layer applies it, gradients included",
          "[nn][grad]") {
  Rng rng{12};
  nn::Dense<double, Dynamic, Dynamic, nn::Tanh, ScaledWeightMap> layer(5, 3, ScaledWeightMap(2.5));
  layer.init_orthogonal(rng, 1.0);
  layer.bias.value.setRandom();
  const Matrix<double> x = Matrix<double>::Random(5, 4);
  const Matrix<double> expected =
      ((2.5 * layer.weight.value * x).colwise() + layer.bias.value.col(0)).array().tanh().matrix();
  REQUIRE((layer.forward(x) - expected).cwiseAbs().maxCoeff() < 1e-14);
  check_model(layer, 5, 3, 4, 3);
  REQUIRE_THROWS_WITH(layer.forward(Matrix<double>::Zero(4, 2)),
                      Catch::Contains("ScaledDense::forward: input has 4 rows, expected 5"));
}

TEST_CASE("LinearRelu (the const form on caller storage) matches finite differences",
          "[nn][grad]") {
  Rng rng{13};
  nn::LinearRelu<double> layer(6, 4);
  layer.init_fan_in_uniform(rng);
  const Matrix<double> x = Matrix<double>::Random(6, 5);
  const Matrix<double> probe = Matrix<double>::Random(4, 5);  // loss = sum(probe ⊙ y)
  auto loss_of = [&](const Matrix<double>& input) {
    Matrix<double> y;
    layer.forward(input, y);
    return y.cwiseProduct(probe).sum();
  };
  Matrix<double> y, dy, dx;
  auto backward = [&] {
    layer.forward(x, y);
    dy = probe;
    layer.backward(x, y, dy, dx);
  };
  REQUIRE(nn::check_param_gradients(
              layer, [&] { return loss_of(x); }, backward)
              .passed());
  backward();
  REQUIRE(nn::check_input_gradient(x, dx, loss_of).passed());
}

TEMPLATE_TEST_CASE("Activation layers pass the gradient check", "[nn][grad]", nn::Relu, nn::Tanh,
                   nn::Elu, nn::Sigmoid) {
  nn::Activation<double, 4, TestType> layer;
  check_model(layer, 4, 4, 5, 3);
}

TEST_CASE("a 3-layer Mlp passes the gradient check", "[nn][grad]") {
  Rng rng{4};
  nn::Mlp<double, nn::Tanh, 6, 16, 8, 3> mlp;
  mlp.init_orthogonal(rng, std::sqrt(2.0), 0.5);
  check_model(mlp, 6, 3, 9, 4);
}

TEST_CASE("DynamicMlp passes the gradient check, with and without hidden layers", "[nn][grad]") {
  Rng rng{5};
  nn::DynamicMlp<double, nn::Relu> deep(7, {12, 5, 9}, 2);
  deep.init_orthogonal(rng, std::sqrt(2.0), 1.0);
  check_model(deep, 7, 2, 6, 5);
  nn::DynamicMlp<double, nn::Relu> linear(7, {}, 2);
  linear.init_fan_in_uniform(rng);
  check_model(linear, 7, 2, 6, 6);
  REQUIRE(deep.num_layers() == 4);
  REQUIRE(deep.hidden_widths() == std::vector<Index>{12, 5, 9});
}

TEST_CASE("Sequential composes layers and passes the gradient check", "[nn][grad]") {
  Rng rng{6};
  nn::Sequential<nn::Dense<double, 4, 8>, nn::Activation<double, 8, nn::Elu>,
                 nn::Dense<double, 8, 2, nn::Tanh>>
      net;
  net.layer<0>().init_orthogonal(rng, 1.0);
  net.layer<2>().init_orthogonal(rng, 1.0);
  check_model(net, 4, 2, 5, 7);
}

TEST_CASE("Sequential checks run-time sizes of adjacent layers", "[nn]") {
  using D = nn::Dense<double>;
  REQUIRE_THROWS_WITH((nn::Sequential<D, D>(D(3, 4), D(5, 2))),
                      Catch::Contains("layer 0 outputs 4 but layer 1 expects 5"));
}

TEST_CASE("shape mismatches at run time throw nasrl::Error naming the sizes", "[nn]") {
  nn::DynamicMlp<float> mlp(18, {64}, 4);
  const Matrix<float> bad = Matrix<float>::Zero(17, 3);
  REQUIRE_THROWS_WITH(mlp.forward(bad), Catch::Contains("input has 17 rows, expected 18"));
  nn::Dense<float, 3, 2> fixed;
  REQUIRE_THROWS_AS(fixed.forward(Matrix<float>::Zero(4, 1)), nasrl::Error);
  fixed.forward(Matrix<float>::Zero(3, 5));
  REQUIRE_THROWS_WITH(fixed.backward(Matrix<float>::Zero(2, 4)),
                      Catch::Contains("gradient is 2x4, expected 2x5"));
  REQUIRE_THROWS_WITH(nn::DynamicMlp<float>(18, {64, 0}, 4),
                      Catch::Contains("hidden width #1 is 0"));
}

TEST_CASE("same seed gives bitwise identical forward and backward", "[nn]") {
  auto run = [](std::uint64_t seed) {
    Rng rng{seed};
    nn::Mlp<float, nn::Tanh, 18, 64, 64, 4> mlp;
    mlp.init_orthogonal(rng, std::sqrt(2.0), 0.01);
    Batch<float, 18> x(18, 32);
    for (Index k = 0; k < x.size(); ++k) x.data()[k] = static_cast<float>(rng.normal());
    Matrix<float> y = mlp.forward(x);
    mlp.backward(Matrix<float>::Ones(4, 32));
    Matrix<float> g = mlp.layer<0>().weight.grad;
    return std::pair{y, g};
  };
  const auto a = run(42), b = run(42), c = run(43);
  REQUIRE(a.first == b.first);
  REQUIRE(a.second == b.second);
  REQUIRE(a.first != c.first);
}
