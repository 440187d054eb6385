#include <iostream>
#include <nasrl/core/rng.hpp>
#include <nasrl/nn/mlp.hpp>

int main() {
  nasrl::core::Rng rng{7};
  nasrl::nn::Mlp<float, nasrl::nn::Tanh, 3, 8, 2> mlp;
  mlp.init_orthogonal(rng, 1.414, 0.01);
  const nasrl::Batch<float, 3> x = nasrl::Batch<float, 3>::Ones(3, 5);
  const auto& y = mlp.forward(x);
  std::cout << "nasrl consumer: output " << y.rows() << "x" << y.cols() << "\n";
  return y.rows() == 2 && y.cols() == 5 ? 0 : 1;
}
