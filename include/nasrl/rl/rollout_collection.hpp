#pragma once
// The first half of a PPO iteration: the actor's policies act in the environments for T steps,
// and the rollout records what happened (inputs, actions, log-probabilities, values, rewards,
// ends, the values to bootstrap from). Reads and updates a TrainerState; its own buffers are
// sized in the constructor, so a step allocates nothing.

#include <algorithm>
#include <cmath>
#include <span>
#include <vector>

#include "nasrl/core/communicator.hpp"
#include "nasrl/core/types.hpp"
#include "nasrl/rl/gaussian.hpp"
#include "nasrl/rl/trainer_state.hpp"

namespace nasrl::rl {

template <class State>
class RolloutCollection {
  using Scalar = typename State::ScalarType;
  static constexpr int obs_dim = State::obs_dim;
  static constexpr int act_dim = State::act_dim;
  static constexpr int critic_in = State::critic_in;

 public:
  explicit RolloutCollection(const State& s) {
    step_inputs_.resize(critic_in, s.envs_count);
    bootstrap_inputs_.resize(critic_in, s.envs_count);
    noise_.resize(act_dim, s.envs_count);
    step_rewards_.resize(s.envs_count);
  }

  // One rollout of s.steps steps from s.current_obs (the envs must have been reset).
  void collect(State& s) {
    s.actor.begin_iteration(s.rng, s.pool);
    std::vector<std::size_t>& ids = architecture_ids_;  // kept: no allocation per iteration
    ids.resize(s.groups);
    for (std::size_t m = 0; m < s.groups; ++m) ids[m] = s.actor.architecture_id(m);
    if (s.distributed()) {
      // Every rank steps the log-stds of every rank's architectures (their gradients arrive
      // through the all-reduce), in the same order everywhere.
      std::vector<double> mine(ids.begin(), ids.end());
      std::vector<double> all(mine.size() * static_cast<std::size_t>(s.comm->size()));
      s.communicate([&](core::Communicator& comm) { comm.allgather(mine, all); });
      ids.assign(all.size(), 0);
      for (std::size_t k = 0; k < all.size(); ++k) ids[k] = static_cast<std::size_t>(all[k]);
    }
    s.log_std.select(ids);
    // Distributed: each rank normalises its rollout with its own running statistics, and the
    // ranks merge what they saw once, at the end of the rollout (one collective per normaliser
    // instead of one per step, each of which made the ranks wait for the slowest env step).
    if (s.distributed()) {
      s.obs_norm_at_sync = s.obs_norm;
      s.return_stats_at_sync = s.return_norm.statistics();
      s.obs_since_sync.clear();
      s.returns_since_sync.clear();
    }
    auto& rollout = s.rollout;
    for (int t = 0; t < s.steps; ++t) {
      if (s.config.normalize_observations) {
        s.obs_norm.update(s.current_obs);
        if (s.distributed()) s.obs_since_sync.update(s.current_obs);
      }
      s.make_inputs(s.current_obs, step_inputs_);
      const Index offset = static_cast<Index>(t) * s.envs_count;
      std::copy_n(step_inputs_.data(), step_inputs_.size(), rollout.inputs.col(offset).data());
      for (Index k = 0; k < noise_.size(); ++k)
        noise_.data()[k] = static_cast<Scalar>(s.rng.normal());
      // Each architecture's policy acts on its own environments' columns with its own buffers,
      // and the critic values every column: independent tasks on the pool, each computing what
      // it computes alone, so the rollout is the same for every thread count.
      s.pool.parallel_for(s.groups + 1, [&](std::size_t m) {
        if (m == s.groups) {
          const auto& values = s.critic.forward(step_inputs_);
          for (Index i = 0; i < s.envs_count; ++i)
            rollout.values(t, i) = static_cast<double>(values(0, i));
          return;
        }
        const Index begin = static_cast<Index>(m) * rollout.envs_per_group();
        const auto& mean = s.actor.policy(m).forward(
            step_inputs_.topRows(obs_dim).middleCols(begin, rollout.envs_per_group()));
        sample_actions(s, mean, s.log_std.of(s.actor.architecture_id(m)).value, t, begin);
      });
      s.envs.step(rollout.actions.middleCols(offset, s.envs_count), s.pool);
      record_step(s, t);
      s.current_obs = s.envs.observations();
    }
    s.make_inputs(s.current_obs, step_inputs_);
    const auto& last_values = s.critic.forward(step_inputs_);
    for (Index i = 0; i < s.envs_count; ++i)
      if (rollout.ends(s.steps - 1, i) == 0)
        rollout.next_values(s.steps - 1, i) = last_values(0, i);
    if (s.distributed())
      s.communicate([&](core::Communicator& comm) {
        s.obs_norm.assign_merged(s.obs_norm_at_sync, s.obs_since_sync, comm);
        s.return_norm.statistics().assign_merged(s.return_stats_at_sync, s.returns_since_sync,
                                                 comm);
      });
  }

 private:
  // Actions mean + std * noise for the envs [begin, begin + mean.cols()) of step t, and their
  // log-probabilities.
  void sample_actions(State& s, const Batch<Scalar>& mean, const Vector<Scalar>& log_std, int t,
                      Index begin) {
    const Index offset = static_cast<Index>(t) * s.envs_count;
    for (Index i = 0; i < mean.cols(); ++i) {
      Scalar* action = s.rollout.actions.col(offset + begin + i).data();
      const Scalar* noise = noise_.col(begin + i).data();
      for (Index k = 0; k < act_dim; ++k) action[k] = mean(k, i) + std::exp(log_std[k]) * noise[k];
      s.rollout.log_probs(t, begin + i) =
          gaussian_log_prob(std::span<const Scalar>(action, act_dim),
                            std::span<const Scalar>(mean.col(i).data(), act_dim), log_std);
    }
  }

  // Rewards (scaled, normalised), ends and the values to bootstrap from, of step t.
  void record_step(State& s, int t) {
    auto& rollout = s.rollout;
    Eigen::VectorXd& rewards = step_rewards_;
    rewards = s.envs.rewards();
    for (Index i = 0; i < s.envs_count; ++i) rewards[i] *= s.config.reward_scale;
    const auto& terminated = s.envs.terminated();
    const auto& truncated = s.envs.truncated();
    auto ended = [&](Index i) {
      return terminated[static_cast<std::size_t>(i)] || truncated[static_cast<std::size_t>(i)];
    };
    if (s.config.normalize_returns)
      s.return_norm.scale(rewards, ended, true, s.distributed() ? &s.returns_since_sync : nullptr);
    for (Index i = 0; i < s.envs_count; ++i) rollout.rewards(t, i) = rewards[i];
    bool any_truncated = false;
    for (Index i = 0; i < s.envs_count; ++i) {
      rollout.ends(t, i) = ended(i) ? 1.0 : 0.0;
      if (t > 0 && rollout.ends(t - 1, i) == 0)
        rollout.next_values(t - 1, i) = rollout.values(t, i);
      if (terminated[static_cast<std::size_t>(i)]) rollout.next_values(t, i) = 0.0;
      any_truncated |=
          truncated[static_cast<std::size_t>(i)] && !terminated[static_cast<std::size_t>(i)];
    }
    if (any_truncated) {  // bootstrap from the value of the final observation
      s.make_inputs(s.envs.final_observations(), bootstrap_inputs_);
      const auto& final_values = s.critic.forward(bootstrap_inputs_);
      for (Index i = 0; i < s.envs_count; ++i)
        if (truncated[static_cast<std::size_t>(i)] && !terminated[static_cast<std::size_t>(i)])
          rollout.next_values(t, i) = final_values(0, i);
    }
    for (const auto& episode : s.envs.finished_episodes()) {
      s.recent_episodes.add(episode.episode_return, episode.length);
      ++s.episodes_this_iteration;
    }
    s.envs.clear_finished_episodes();
  }

  Batch<Scalar, critic_in> step_inputs_;
  Batch<Scalar, critic_in> bootstrap_inputs_;
  Batch<Scalar, act_dim> noise_;
  std::vector<std::size_t> architecture_ids_;  // of this iteration's groups (all ranks')
  Eigen::VectorXd step_rewards_;               // this step's rewards, scaled
};

}  // namespace nasrl::rl
