// backward_params: the parameter gradients of backward() without the first layer's input
// gradient, bitwise the same (the trainer's update calls it on policies and critics).

#include <catch2/catch.hpp>
#include <nasrl/core/param.hpp>
#include <nasrl/core/rng.hpp>
#include <nasrl/nn/dense.hpp>
#include <nasrl/nn/dynamic_mlp.hpp>
#include <nasrl/nn/layer.hpp>
#include <nasrl/nn/mlp.hpp>
#include <vector>

using namespace nasrl;

namespace {

// Every parameter gradient of `net`, flattened in visit order.
template <class Net>
std::vector<double> gradients(Net& net) {
  std::vector<double> all;
  net.visit_params([&](auto& param) {
    for (Index k = 0; k < param.grad.size(); ++k) all.push_back(param.grad.data()[k]);
  });
  return all;
}

// The gradients of backward(dy) and of backward_params(dy) from two copies of `net`.
template <class Net>
void require_same_parameter_gradients(const Net& net, Index inputs, Index outputs) {
  core::Rng rng(3);
  Batch<double> x(inputs, 9), dy(outputs, 9);
  for (Index k = 0; k < x.size(); ++k) x.data()[k] = rng.normal();
  for (Index k = 0; k < dy.size(); ++k) dy.data()[k] = rng.normal();
  Net full = net, params_only = net;
  core::zero_grad(full, params_only);
  full.forward(x);
  full.backward(dy);
  params_only.forward(x);
  nn::backward_params(params_only, dy);
  const auto expected = gradients(full);
  REQUIRE(!expected.empty());
  REQUIRE(gradients(params_only) == expected);
}

}  // namespace

TEST_CASE("backward_params gives backward's parameter gradients bitwise", "[nn][backward]") {
  core::Rng rng(11);
  SECTION("Dense") {
    nn::Dense<double, Dynamic, Dynamic, nn::Tanh> layer(5, 4);
    layer.init_fan_in_uniform(rng);
    layer.bias.value.setRandom();
    require_same_parameter_gradients(layer, 5, 4);
  }
  SECTION("DynamicMlp with two, one and no hidden layers") {
    for (const std::vector<Index>& hidden :
         {std::vector<Index>{6, 3}, std::vector<Index>{6}, std::vector<Index>{}}) {
      nn::DynamicMlp<double, nn::Relu> mlp(5, hidden, 2);
      mlp.init_orthogonal(rng, 1.4, 0.5);
      require_same_parameter_gradients(mlp, 5, 2);
    }
  }
  SECTION("Mlp") {
    nn::Mlp<double, nn::Tanh, 5, 8, 8, 1> mlp;
    mlp.init_orthogonal(rng, 1.0, 1.0);
    require_same_parameter_gradients(mlp, 5, 1);
  }
}
