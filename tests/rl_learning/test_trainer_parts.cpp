#include <catch2/catch.hpp>
#include <filesystem>
#include <nasrl/core/param.hpp>
#include <nasrl/env/pendulum.hpp>
#include <nasrl/nn/mlp.hpp>
#include <nasrl/rl/ppo.hpp>
#include <vector>

#include "../support/test_config.hpp"

using namespace nasrl;

namespace {
template <class Trainer>
std::vector<Matrix<float>> parameters_of(Trainer& trainer) {
  std::vector<Matrix<float>> values;
  trainer.actor().visit_params([&](auto& p) { values.push_back(p.value); });
  trainer.critic().visit_params([&](auto& p) { values.push_back(p.value); });
  return values;
}

using SmallCritic = nn::Mlp<float, nn::Tanh, 3, 16, 1>;
using SmallCriticTrainer = rl::Trainer<env::Pendulum, rl::FixedActor<float>, float, SmallCritic>;

rl::FixedActor<float> small_actor(std::uint64_t seed) {
  core::Rng rng(seed);
  return rl::FixedActor<float>(3, {16}, 1, rng);
}
}  // namespace

TEST_CASE("a trainer takes its critic as a template parameter and checkpoints it", "[trainer]") {
  const rl::PpoConfig config = test_config(4, 32, 2);
  env::VecEnv<env::Pendulum> envs(config.num_envs, 3, 1);
  SmallCriticTrainer trainer(config, small_actor(1), envs, core::Rng{2});
  REQUIRE(core::num_params(trainer.critic()) == 3 * 16 + 16 + 16 + 1);
  trainer.train(2 * config.samples_per_iteration());
  const auto path = std::filesystem::temp_directory_path() / "nasrl_small_critic.ckpt";
  trainer.save_checkpoint(path);

  env::VecEnv<env::Pendulum> other_envs(config.num_envs, 3, 1);
  SmallCriticTrainer resumed(config, small_actor(9), other_envs, core::Rng{9});
  resumed.load_checkpoint(path);
  REQUIRE(parameters_of(resumed) == parameters_of(trainer));

  // The default critic (64-64) cannot read the small one's records; it stays as it was.
  env::VecEnv<env::Pendulum> default_envs(config.num_envs, 3, 1);
  rl::Ppo<env::Pendulum> ppo(config, default_envs, core::Rng{4});
  const auto before = parameters_of(ppo);
  REQUIRE_THROWS_WITH(ppo.load_checkpoint(path), Catch::Contains("critic"));
  REQUIRE(parameters_of(ppo) == before);
  std::filesystem::remove(path);
}

TEST_CASE("Ppo trains any layer as its policy, as a hand-built FixedActor trainer does",
          "[trainer]") {
  using Policy = nn::Mlp<float, nn::Relu, 3, 8, 1>;
  const rl::PpoConfig config = test_config(4, 32, 2);
  auto make_policy = [] {
    Policy policy;
    core::Rng init(5);
    policy.init_orthogonal(init, std::sqrt(2.0), 0.01);
    return policy;
  };
  env::VecEnv<env::Pendulum> envs_a(config.num_envs, 3, 1);
  rl::Ppo<env::Pendulum, float, Policy> ppo(config, make_policy(), envs_a, core::Rng{6}, "8");
  ppo.train(3 * config.samples_per_iteration());

  env::VecEnv<env::Pendulum> envs_b(config.num_envs, 3, 1);
  rl::Trainer<env::Pendulum, rl::FixedActor<float, Policy>> by_hand(
      config, rl::FixedActor<float, Policy>(make_policy(), "8"), envs_b, core::Rng{6});
  by_hand.train(3 * config.samples_per_iteration());
  REQUIRE(parameters_of(ppo) == parameters_of(by_hand));
  REQUIRE(ppo.actor().description() == "8");
  REQUIRE(ppo.iteration() == 3);
}

TEST_CASE("PPO gives bitwise the same parameters with 1, 2 and 3 threads", "[trainer]") {
  // The policy and the critic act, and learn, as two tasks on the pool: which thread runs which
  // must not change a bit.
  auto run = [](int threads) {
    rl::PpoConfig config = test_config(4, 32, 2);
    config.env_threads = threads;
    env::VecEnv<env::Pendulum> envs(config.num_envs, 5, threads);
    rl::Ppo<env::Pendulum> ppo(config, envs, core::Rng{8});
    ppo.train(3 * config.samples_per_iteration());
    return parameters_of(ppo);
  };
  const auto one = run(1);
  REQUIRE(one == run(2));
  REQUIRE(one == run(3));
}

TEST_CASE("a trainer steps its envs on its own pool, whatever threads the VecEnv has",
          "[trainer]") {
  rl::PpoConfig config = test_config(4, 16, 1);
  config.env_threads = 2;
  env::VecEnv<env::Pendulum> envs(config.num_envs, 3, 1);  // a VecEnv with no workers of its own
  envs.set_serial_below(0);  // every step that has threads to go to goes to them
  SmallCriticTrainer trainer(config, small_actor(1), envs, core::Rng{2});
  trainer.train(config.samples_per_iteration());
  REQUIRE(envs.last_step_parallel());  // so it ran on the trainer's two threads
}
