// Sparse policies inside the real PPO trainer (Pendulum, a few iterations): the structure the
// sparse layers promise survives minibatch Adam steps, gradient clipping and all.
#include <catch2/catch.hpp>
#include <cmath>
#include <nasrl/env/pendulum.hpp>
#include <nasrl/env/vec_env.hpp>
#include <nasrl/nn/dynamic_mlp.hpp>
#include <nasrl/nn/sparse/l1_penalized.hpp>
#include <nasrl/nn/sparse/tree_mlp.hpp>
#include <nasrl/rl/ppo.hpp>

#include "../support/test_config.hpp"

using namespace nasrl;

namespace {
rl::PpoConfig small_config() {
  rl::PpoConfig config = test_config(4, 64);
  config.epochs = 4;
  config.learning_rate = 3e-3;
  return config;
}
constexpr long iterations = 4;
}  // namespace

TEST_CASE("masked tree weights stay exactly zero through PPO training", "[nn_sparse][ppo]") {
  using Tree = nn::sparse::TreeMlp<float>;
  const rl::PpoConfig config = small_config();
  // Pendulum's 3 inputs: pairs {0, 1} and {2}, 4 units each; layer 2 combines units i and i + 4.
  Tree tree(nn::sparse::binary_tree(3, {2, 2}, 4), 1);
  core::Rng init{5};
  tree.init_orthogonal(init, std::sqrt(2.0), 0.01);
  std::vector<Matrix<float>> initial;
  for (std::size_t l = 0; l < tree.num_hidden(); ++l)
    initial.push_back(tree.hidden(l).weight.value);

  env::VecEnv<env::Pendulum> envs(config.num_envs, 6, 1);
  rl::Ppo<env::Pendulum, float, Tree> trainer(config, std::move(tree), envs, core::Rng{7}, "tree");
  trainer.train(iterations * config.samples_per_iteration());
  REQUIRE(trainer.iteration() == iterations);

  auto& trained = trainer.actor().policy(0);
  for (std::size_t l = 0; l < trained.num_hidden(); ++l) {
    const auto& layer = trained.hidden(l);
    const auto off = (1.0f - layer.mask().array());
    INFO("hidden layer " << l);
    REQUIRE((layer.weight.value.array() * off).abs().maxCoeff() == 0.0f);
    const auto* moments = trainer.optimizer().find_moments(layer.weight);
    REQUIRE(moments != nullptr);
    REQUIRE((moments->m.array() * off).abs().maxCoeff() == 0.0f);
    // the connections that exist did train
    REQUIRE((layer.weight.value - initial[l]).cwiseAbs().maxCoeff() > 1e-3f);
  }
}

TEST_CASE("L1Penalized inside the PPO trainer shrinks the penalised weights", "[nn_sparse][ppo]") {
  using Mlp = nn::DynamicMlp<float, nn::Tanh>;
  using Policy = nn::sparse::L1Penalized<Mlp>;
  const rl::PpoConfig config = small_config();
  // The same run (same seeds) with and without the penalty.
  auto run = [&](double lambda) {
    Mlp mlp(3, {16, 16}, 1);
    core::Rng init{8};
    mlp.init_orthogonal(init, std::sqrt(2.0), 0.01);
    env::VecEnv<env::Pendulum> envs(config.num_envs, 9, 1);
    rl::Ppo<env::Pendulum, float, Policy> trainer(config, Policy(mlp, lambda, {{0, 1}}), envs,
                                                  core::Rng{10}, "l1");
    trainer.train(iterations * config.samples_per_iteration());
    const auto& model = trainer.actor().policy(0).model();
    return model.weight(0).value.cwiseAbs().sum() + model.weight(1).value.cwiseAbs().sum();
  };
  const double plain = run(0.0);
  const double penalised = run(0.02);
  INFO("sum |w| of the hidden layers: plain " << plain << ", with L1 " << penalised);
  REQUIRE(penalised < 0.9 * plain);
}
