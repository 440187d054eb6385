#pragma once
// A TrainerState in a checkpoint: everything needed to continue exactly (parameters, Adam's
// moments and step count, normalisers, RNG, counters, the progress line's episode window, and the
// environments' states when they support snapshots). Trainer::load_checkpoint makes reading
// all-or-nothing.

#include <cmath>
#include <cstdint>
#include <string>

#include "nasrl/core/checkpoint.hpp"
#include "nasrl/core/error.hpp"
#include "nasrl/env/env.hpp"
#include "nasrl/rl/trainer_state.hpp"

namespace nasrl::rl {

namespace detail {
// Log-std vectors, every architecture's.
template <class LogStds, class F>
void visit_log_std_records(LogStds& log_std, F&& f) {
  int index = 0;
  log_std.visit_all(
      [&](auto& param) { f("log_std/" + std::to_string(index++) + "/value", param.value); });
}

// Adam's moments of every parameter it steps, in a fixed order: the actor's, the critic's and
// every architecture's log-std (also those no iteration has selected yet: zero moments).
template <class State, class F>
void visit_moment_records(State& s, F&& f) {
  int index = 0;
  auto visit = [&](auto& param) {
    auto& moments = s.adam.moments_of(param);
    const std::string base = "adam/moments/" + std::to_string(index++);
    f(base + "/m", moments.m);
    f(base + "/v", moments.v);
  };
  s.actor.visit_params(visit);
  s.critic.visit_params(visit);
  s.log_std.visit_all(visit);
}
}  // namespace detail

template <class State>
void save_trainer_state(State& s, core::CheckpointWriter& writer) {
  writer.add_int("trainer/iteration", s.iteration);
  writer.add_int("trainer/env_steps", s.env_steps);
  writer.add_int("trainer/total_iterations", s.total_iterations);
  writer.add_int("trainer/started", s.started ? 1 : 0);
  writer.add_int("trainer/obs_dim", State::obs_dim);
  writer.add_int("trainer/act_dim", State::act_dim);
  writer.add_int("adam/steps", s.adam.steps());
  writer.add_matrix("adam/learning_rate", Matrix<double, 1, 1>::Constant(s.adam.learning_rate()));
  writer.add_rng("trainer/rng", s.rng);
  s.actor.save(writer, "actor");
  writer.add_params("critic", s.critic);
  auto add = [&](const std::string& name, const auto& matrix) { writer.add_matrix(name, matrix); };
  detail::visit_log_std_records(s.log_std, add);
  detail::visit_moment_records(s, add);
  s.obs_norm.save(writer, "obs_norm");
  s.return_norm.save(writer, "return_norm");
  writer.add_matrix("trainer/current_obs", s.current_obs);
  Eigen::MatrixXd recent(2, static_cast<Index>(s.recent_episodes.size()));
  for (std::size_t k = 0; k < s.recent_episodes.size(); ++k) {
    recent(0, static_cast<Index>(k)) = s.recent_episodes.episode_return(k);
    recent(1, static_cast<Index>(k)) = s.recent_episodes.length(k);
  }
  writer.add_int("trainer/recent_episode_count", recent.cols());
  writer.add_matrix("trainer/recent_episodes", recent);
  if constexpr (env::SnapshotEnv<typename State::EnvType>) s.envs.save(writer, "envs");
}

// Reads every part in turn (a refused record throws midway: the caller restores). Environments
// are read only on rank 0 (the file holds rank 0's).
template <class State>
void read_trainer_state(State& s, const core::CheckpointReader& reader) {
  const std::int64_t iteration = reader.read_int("trainer/iteration");
  const std::int64_t env_steps = reader.read_int("trainer/env_steps");
  const std::int64_t total_iterations = reader.read_int("trainer/total_iterations");
  const std::int64_t adam_steps = reader.read_int("adam/steps");
  core::require(iteration >= 0 && env_steps >= 0 && total_iterations >= 0 && adam_steps >= 0,
                "checkpoint '", reader.source(), "': iteration ", iteration, ", env steps ",
                env_steps, ", total iterations ", total_iterations, ", Adam steps ", adam_steps,
                ", expected counts >= 0");
  s.iteration = iteration;
  s.env_steps = env_steps;
  s.total_iterations = total_iterations;
  s.started = reader.read_int("trainer/started") != 0;
  s.adam.set_steps(adam_steps);
  Matrix<double, 1, 1> lr;
  reader.read_matrix("adam/learning_rate", lr);
  core::require(std::isfinite(lr(0, 0)) && lr(0, 0) >= 0, "checkpoint '", reader.source(),
                "': adam/learning_rate = ", lr(0, 0), ", expected a finite rate >= 0");
  s.adam.set_learning_rate(lr(0, 0));
  reader.read_rng("trainer/rng", s.rng);
  s.actor.load(reader, "actor");
  reader.read_params("critic", s.critic);
  auto read = [&](const std::string& name, auto& matrix) { reader.read_matrix(name, matrix); };
  detail::visit_log_std_records(s.log_std, read);
  detail::visit_moment_records(s, read);
  s.obs_norm.load(reader, "obs_norm");
  s.return_norm.load(reader, "return_norm");
  // Empty until the first iteration resets the environments.
  const bool has_obs = s.started || reader.record("trainer/current_obs").rows != 0;
  s.current_obs.resize(has_obs ? State::obs_dim : 0, has_obs ? s.envs_count : 0);
  reader.read_matrix("trainer/current_obs", s.current_obs);
  s.recent_episodes.clear();
  if (reader.contains("trainer/recent_episodes")) {  // absent in checkpoints before 2026-12-12
    const auto count = reader.read_int("trainer/recent_episode_count");
    core::require(count >= 0 && count <= 100, "checkpoint '", reader.source(),
                  "': trainer/recent_episode_count = ", count, ", expected 0..100");
    Eigen::MatrixXd recent(2, static_cast<Index>(count));
    reader.read_matrix("trainer/recent_episodes", recent);
    for (Index k = 0; k < recent.cols(); ++k) s.recent_episodes.add(recent(0, k), recent(1, k));
  }
  if (s.comm == nullptr || s.comm->rank() == 0) {
    if constexpr (env::SnapshotEnv<typename State::EnvType>) s.envs.load(reader, "envs");
  }
}

}  // namespace nasrl::rl
