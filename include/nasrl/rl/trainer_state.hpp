#pragma once
// TrainerState: the data of a PPO run, kept apart from the operations on it (RLtools' layout):
// rollout_collection.hpp fills the rollout, ppo_update.hpp learns from it,
// trainer_checkpoint.hpp saves and restores it, and trainer.hpp runs the loop and its side
// effects. Everything is sized in the constructor.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <string>
#include <utility>

#include "nasrl/core/adam.hpp"
#include "nasrl/core/checkpoint.hpp"
#include "nasrl/core/communicator.hpp"
#include "nasrl/core/error.hpp"
#include "nasrl/core/rng.hpp"
#include "nasrl/core/thread_pool.hpp"
#include "nasrl/env/env.hpp"
#include "nasrl/env/vec_env.hpp"
#include "nasrl/nn/mlp.hpp"
#include "nasrl/rl/config.hpp"
#include "nasrl/rl/gaussian.hpp"
#include "nasrl/rl/iteration_log.hpp"
#include "nasrl/rl/rollout.hpp"
#include "nasrl/rl/running_norm.hpp"

namespace nasrl::rl {

// The policy side of a trainer (FixedActor for PPO, GhnActor for HyperPPO): `groups()` policies
// per iteration, one per architecture, each acting on a contiguous chunk of the environments.
// begin_iteration makes them; refresh(pool) makes them again after each optimiser step but an
// iteration's last; accumulate(pool, beside) runs after the policies' backward, running beside()
// once (on the pool if the actor has parallel work).
// critic_features(m, out) writes architecture m's critic_feature_dim features into `out`, a
// column block of the critic's inputs (an rvalue); visit_params(f) calls f on every trainable
// core::Param.
namespace detail {
struct NothingBeside {
  void operator()() const {}
};
struct AnyParamVisitor {
  template <class P>
  void operator()(P&) const {}
};
}  // namespace detail

template <class A>
concept TrainerActor = requires(A& actor, const A& const_actor, std::size_t m, core::Rng& rng,
                                core::ThreadPool& pool, core::CheckpointWriter& writer,
                                const core::CheckpointReader& reader, const std::string& prefix,
                                detail::NothingBeside beside, detail::AnyParamVisitor visitor,
                                Eigen::MatrixXf& inputs) {
  { A::per_architecture_std } -> std::convertible_to<bool>;
  { A::critic_feature_dim } -> std::convertible_to<int>;
  { const_actor.groups() } -> std::convertible_to<std::size_t>;
  actor.begin_iteration(rng, pool);
  actor.policy(m);
  { const_actor.architecture_id(m) } -> std::convertible_to<std::size_t>;
  actor.refresh(pool);
  actor.accumulate(pool, beside);
  const_actor.critic_features(m, inputs.col(0));  // a column block, as make_inputs passes
  actor.visit_params(visitor);
  actor.save(writer, prefix);
  actor.load(reader, prefix);
};

// The reference critic: a tanh MLP 64-64 on [normalised observation, architecture features].
template <class Scalar, int Inputs>
using DefaultCritic = nn::Mlp<Scalar, nn::Tanh, Inputs, 64, 64, 1>;

template <env::Env E, TrainerActor Actor, class Scalar, class Critic>
struct TrainerState {
  static constexpr int obs_dim = E::obs_dim;
  static constexpr int act_dim = E::act_dim;
  static constexpr int critic_in = obs_dim + Actor::critic_feature_dim;
  using EnvType = E;
  using ActorType = Actor;
  using ScalarType = Scalar;
  using CriticType = Critic;
  static_assert(
      !requires { Critic::in_dim; } || Critic::in_dim == Dynamic || Critic::in_dim == critic_in,
      "the critic's input size must be obs_dim + the actor's critic_feature_dim");

  TrainerState(const PpoConfig& run_config, Actor run_actor, env::VecEnv<E>& run_envs,
               core::Rng run_rng, std::size_t num_architectures)
      : config(validated(run_config, run_actor.groups())),
        actor(std::move(run_actor)),
        envs(run_envs),
        rng(run_rng),
        log_std(Actor::per_architecture_std ? config.std_mode : StdMode::csd, act_dim,
                num_architectures, config.initial_log_std),
        adam(core::AdamConfig{.learning_rate = config.learning_rate,
                              .epsilon = config.adam_epsilon}),
        pool(config.env_threads, core::Denormals::flush),
        obs_norm(obs_dim),
        return_norm(config.num_envs, config.gamma),
        groups(actor.groups()),
        steps(config.rollout_steps),
        envs_count(config.num_envs),
        rollout(critic_in, act_dim, steps, envs_count, groups, config.minibatches) {
    core::require(envs.size() == config.num_envs, "Trainer: the VecEnv has ", envs.size(),
                  " environments, the config says num_envs = ", config.num_envs);
    critic.init_orthogonal(rng, std::sqrt(2.0), 1.0);
    // The KL-adaptive rule moves the rate within [min, max]; it starts there too.
    if (config.kl_adaptive)
      adam.set_learning_rate(
          std::clamp(config.learning_rate, config.min_learning_rate, config.max_learning_rate));
  }

  [[nodiscard]] bool distributed() const { return comm != nullptr && comm->size() > 1; }
  [[nodiscard]] long ranks() const { return comm != nullptr ? comm->size() : 1; }
  // The stream of this rank's architectures, action noise and minibatch order (ranks > 0).
  [[nodiscard]] std::uint64_t rank_stream() const {
    return 0x6e61'7372'6c00'0000ULL + static_cast<std::uint64_t>(comm->rank());
  }

  // Runs a collective and adds its wall time to this iteration's communication time.
  template <class F>
  void communicate(F&& collective) {
    const auto start = std::chrono::steady_clock::now();
    collective(*comm);
    communication_seconds +=
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }

  // Normalised observations (and architecture features) of every env into `out`.
  void make_inputs(const Matrix<double>& raw, Batch<Scalar, critic_in>& out) {
    auto top = out.topRows(obs_dim);
    if (config.normalize_observations)
      obs_norm.normalize(raw, top);
    else
      top = raw.template cast<Scalar>();
    if constexpr (Actor::critic_feature_dim > 0)
      for (std::size_t m = 0; m < groups; ++m)
        for (Index i = 0; i < rollout.envs_per_group(); ++i)
          actor.critic_features(m, out.bottomRows(Actor::critic_feature_dim)
                                       .col(static_cast<Index>(m) * rollout.envs_per_group() + i));
  }

  // The config, checked before any member is built from it.
  static const PpoConfig& validated(const PpoConfig& c, std::size_t architectures) {
    validate(c, static_cast<int>(architectures));
    return c;
  }

  PpoConfig config;
  Actor actor;
  env::VecEnv<E>& envs;
  core::Rng rng;
  Critic critic;
  LogStd<Scalar> log_std;
  core::Adam adam;
  // The run's threads (config.env_threads): they step the envs in the rollout and run the update.
  // Subnormals flushed (the envs' physics keeps them, see VecEnv): the Adam moments of GHN
  // decoder columns that an iteration does not use decay into that range.
  core::ThreadPool pool;
  core::RunningNorm<obs_dim> obs_norm;
  ReturnNorm return_norm;

  std::size_t groups;
  int steps;
  Index envs_count;
  Rollout<Scalar> rollout;
  Matrix<double> current_obs;  // the envs' observations; empty until the first reset

  long iteration = 0;
  long env_steps = 0;
  long total_iterations = 0;
  bool started = false;  // the envs were reset
  long episodes_this_iteration = 0;
  EpisodeWindow recent_episodes;  // the progress line's mean return

  core::Communicator* comm = nullptr;  // set by Trainer::distribute()
  core::GradientAverager<Scalar> averager;
  double communication_seconds = 0;  // this iteration's
  // Normaliser statistics at the last merge, and this rank's samples since (distributed only).
  core::RunningNorm<obs_dim> obs_norm_at_sync, obs_since_sync;
  core::RunningNorm<1> return_stats_at_sync, returns_since_sync;
};

}  // namespace nasrl::rl
