#pragma once
// Ppo<E>: regular PPO with one fixed MLP policy (ReLU hidden layers, linear mean, widths from
// PpoConfig::policy_hidden) — the baseline of every comparison.

#include "nasrl/rl/actor.hpp"
#include "nasrl/rl/trainer.hpp"

namespace nasrl::rl {

template <env::Env E, class Scalar = float>
class Ppo : public Trainer<E, FixedActor<Scalar>, Scalar> {
  using Base = Trainer<E, FixedActor<Scalar>, Scalar>;

 public:
  Ppo(const PpoConfig& config, env::VecEnv<E>& envs, core::Rng rng)
      : Base(config, make_actor(config, rng), envs, rng.split(1)) {}

  typename FixedActor<Scalar>::PolicyType& policy() { return this->actor().policy(0); }
  const typename FixedActor<Scalar>::PolicyType& policy() const { return this->actor().policy(0); }

 private:
  static FixedActor<Scalar> make_actor(const PpoConfig& config, core::Rng& rng) {
    const std::vector<Index> hidden(config.policy_hidden.begin(), config.policy_hidden.end());
    return FixedActor<Scalar>(E::obs_dim, hidden, E::act_dim, rng);
  }
};

}  // namespace nasrl::rl
