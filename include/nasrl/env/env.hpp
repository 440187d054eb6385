#pragma once
// The environment interface (EnvPool-style, narrow): fixed compile-time observation and action
// sizes, reset(seed) -> observation, step(action) -> Step. Observations and actions are double
// vectors (physics precision); trainers cast to their own scalar.

#include <cmath>
#include <concepts>
#include <cstdint>

#include <string>

#include "nasrl/core/checkpoint.hpp"
#include "nasrl/core/error.hpp"
#include "nasrl/core/types.hpp"

namespace nasrl::env {

template <int ObsDim, class Info>
struct Step {
  Vector<double, ObsDim> observation;
  double reward = 0.0;
  bool terminated = false;  // a true end (crash, fall, divergence): no bootstrapping
  bool truncated = false;   // time limit: bootstrap from the value of `observation`
  Info info{};
};

template <class E>
concept Env = requires(E& env, const typename E::Action& action, std::uint64_t seed) {
  { E::obs_dim } -> std::convertible_to<int>;
  { E::act_dim } -> std::convertible_to<int>;
  typename E::Info;
  typename E::Config;
  requires std::same_as<typename E::Observation, Vector<double, E::obs_dim>>;
  requires std::same_as<typename E::Action, Vector<double, E::act_dim>>;
  { env.reset(seed) } -> std::same_as<typename E::Observation>;
  { env.step(action) } -> std::same_as<Step<E::obs_dim, typename E::Info>>;
  { env.max_episode_steps() } -> std::convertible_to<int>;
};

// An environment whose complete state (mid-episode) can be saved and restored, so that a
// checkpointed training run resumes bitwise exactly.
template <class E>
concept SnapshotEnv = Env<E> &&
    requires(const E& env, E& target, core::CheckpointWriter& writer,
             const core::CheckpointReader& reader, const std::string& prefix) {
  env.save_state(writer, prefix);
  target.load_state(reader, prefix);
};

// Rejects NaN/Inf actions with an error naming the entry, and clips the rest to [-1, 1].
template <int ActDim>
Vector<double, ActDim> checked_clipped_action(const Vector<double, ActDim>& action,
                                              const char* env_name) {
  for (Index i = 0; i < action.size(); ++i)
    core::require(std::isfinite(action[i]), env_name, "::step: action[", i, "] = ", action[i],
                  ", expected a finite value (actions are clipped to [-1, 1])");
  return action.cwiseMax(-1.0).cwiseMin(1.0);
}

// Column i of an obs_dim x n batch of observations (stored with dynamic sizes) as E's fixed-size
// observation: one exact copy, where assigning a fixed vector to a dynamic column would run packet
// loops of the wrong length (and trip GCC's -Warray-bounds under AVX-512).
template <class E>
Eigen::Map<typename E::Observation> observation_column(Matrix<double>& observations, Index i) {
  return Eigen::Map<typename E::Observation>(observations.col(i).data());
}

}  // namespace nasrl::env
