#pragma once
// Ppo<E>: regular PPO with one fixed policy — by default the ReLU MLP of
// PpoConfig::policy_hidden with a linear mean (the baseline of every comparison), or any
// nn::Layer the caller built: a sparse layer stack, a DARTS supernet or discretised cell
// (Ppo<E, float, Policy>(config, std::move(policy), envs, rng)). The critic is the reference
// tanh 64-64 MLP unless `Critic` names another (e.g. nn::Mlp<float, nn::Relu, E::obs_dim, 64, 64,
// 1>).

#include <string>
#include <utility>
#include <vector>

#include "nasrl/nn/dynamic_mlp.hpp"
#include "nasrl/nn/layer.hpp"
#include "nasrl/rl/actor.hpp"
#include "nasrl/rl/trainer.hpp"

namespace nasrl::rl {

template <env::Env E, class Scalar = float, nn::Layer Policy = nn::DynamicMlp<Scalar, nn::Relu>,
          class Critic = DefaultCritic<Scalar, E::obs_dim>>
class Ppo : public Trainer<E, FixedActor<Scalar, Policy>, Scalar, Critic> {
  using Actor = FixedActor<Scalar, Policy>;
  using Base = Trainer<E, Actor, Scalar, Critic>;

 public:
  // The MLP of config.policy_hidden, initialised from `rng` (orthogonal, PPO's gains).
  Ppo(const PpoConfig& config, env::VecEnv<E>& envs,
      core::Rng rng) requires std::same_as<Policy, nn::DynamicMlp<Scalar, nn::Relu>>
      : Base(config, make_actor(config, rng), envs, rng.split(1)) {}

  // A policy the caller built and initialised; `name` is its description() (default: its size).
  Ppo(const PpoConfig& config, Policy policy, env::VecEnv<E>& envs, core::Rng rng,
      std::string name = {})
      : Base(config, Actor(std::move(policy), std::move(name)), envs, rng) {}

  Policy& policy() { return this->actor().policy(0); }
  const Policy& policy() const { return this->actor().policy(0); }

 private:
  static Actor make_actor(const PpoConfig& config, core::Rng& rng) {
    const std::vector<Index> hidden(config.policy_hidden.begin(), config.policy_hidden.end());
    return Actor(E::obs_dim, hidden, E::act_dim, rng);
  }
};

}  // namespace nasrl::rl
