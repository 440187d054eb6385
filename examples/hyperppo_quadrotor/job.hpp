#pragma once
// The main job's parts, one translation unit each so that a 2-core build compiles them side by
// side: search.cpp (HyperPPO training, staged evaluation, picks, export), tuning.cpp (PPO on one
// architecture: fine-tuning from the GHN's estimate, or from scratch), report.cpp (plots,
// trajectory, the table over seeds), main.cpp (flags and the loop over seeds).

#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "../common/search_options.hpp"
#include "nasrl/arch/architecture.hpp"
#include "nasrl/arch/search_space.hpp"
#include "nasrl/core/communicator.hpp"
#include "nasrl/env/bullet/quadrotor.hpp"
#include "nasrl/env/bullet/quadrotor_error_integral.hpp"
#include "nasrl/eval/evaluate.hpp"
#include "nasrl/eval/selection.hpp"
#include "nasrl/eval/table.hpp"
#include "nasrl/nn/dynamic_mlp.hpp"
#include "nasrl/rl/config.hpp"
#include "nasrl/rl/running_norm.hpp"

namespace hyperppo_quadrotor {

namespace fs = std::filesystem;
// The policies' observation: the quadrotor's 18 entries, or with the build's
// NASRL_MAIN_JOB_ERROR_INTEGRAL (CMake) also the integral of the position error (21), or with
// NASRL_MAIN_JOB_GOAL_SHIFT the 18 entries with that integral shifting the goal (training and
// every evaluation).
#if NASRL_MAIN_JOB_ERROR_INTEGRAL
using Quad = nasrl::env::bullet::QuadrotorWithErrorIntegral;
#elif NASRL_MAIN_JOB_GOAL_SHIFT
using Quad = nasrl::env::bullet::QuadrotorWithGoalShift;
#else
using Quad = nasrl::env::bullet::Quadrotor;
#endif
// What --goal-shift judges every policy on (training stays on Quad).
using ShiftedQuad = nasrl::env::bullet::QuadrotorWithGoalShift;
using Policy = nasrl::nn::DynamicMlp<float, nasrl::nn::Relu>;
using ObsNorm = nasrl::core::RunningNorm<Quad::obs_dim>;

// The shared run and search flags (steps, out, resume, config, stages, probe curve,
// fine-tuning steps and candidates) with the main job's defaults, then its own.
struct Options : nasrl_examples::SearchOptions {
  Options() {
    steps = 12'000'000;
    out = "out/hyperppo_quadrotor";
    eval_episodes = 4;
    eval_envs = 256;
    finetune_steps = 10'000'000;
  }
  std::string scenario = "static_goal";
  // The search space: every MLP of space_depths[0]..space_depths[1] hidden layers whose widths
  // are drawn from space_widths; the seed's 2800 architectures by default. A smaller space (e.g.
  // one hidden layer only) separates what the GHN learns for a few architectures from what the
  // whole space costs them.
  std::vector<nasrl::Index> space_widths{4, 8, 16, 32, 64, 128, 256};
  std::vector<int> space_depths{1, 4};
  [[nodiscard]] nasrl::arch::SearchSpace search_space() const {
    return nasrl::arch::SearchSpace::mlp(space_widths, space_depths.at(1), space_depths.at(0));
  }
  std::string judge_scenario;  // empty: the training scenario
  bool evaluate_only = false;  // judge the --resume checkpoint's GHN as it is, no training
  std::vector<std::string> judge_archs;  // also judged on the finalists' episodes
  std::string export_arch;               // with --resume: export this architecture's estimate only
  std::vector<long> keep_checkpoints;    // env steps at which a copy of the checkpoint is kept
  int seeds = 1;  // > 1: seeds seed, seed + 1, ... each in out/seed_<s>, then one table
  // The export rule: the fewest-parameter finalist within both limits (100 episodes).
  double hover_distance = 0.25;
  double max_crash_rate = 0.05;
  std::vector<std::string> finetune_archs;   // candidates by name instead, in this order
  std::string finetune_log_std = "initial";  // or "search" (rl::StartingLogStd)
  bool baseline = false;  // PPO from scratch on the exported architecture (the seed's Table I)
  std::vector<long> baseline_hidden;  // and PPO from scratch on these widths
  // Training episodes end (truncated, bootstrapped) after this many seconds; evaluation keeps the
  // 15 s episode. With 15 s episodes the early crash leaves >90 % of the samples on the floor and
  // only ~5 episode starts per iteration, and PPO did not learn to hover in 6 M steps; with 2 s
  // it hovers after ~2 M.
  double train_episode_seconds = 2.0;
  // Robustness: training on a new randomised airframe per episode (--randomize), and each pick
  // judged on `airframes` fixed randomised airframes, airframe_episodes episodes each. With
  // robust_distance > 0 the export rule also requires the worst airframe's hover error to be at
  // most robust_distance and its crash rate at most max_crash_rate.
  bool randomize = false;
  int airframes = 10;
  int airframe_episodes = 10;
  double robust_distance = 0.0;
  // Every judgement (the staged evaluation, the fine-tuned candidates', the export's, the
  // airframes, the trajectory) flies the policies with the integral of the position error shifting
  // the goal they see (ShiftedQuad), as a firmware adds it to the exported 18-input policy;
  // training is unchanged. On by default (README, "The main job"); off in the
  // NASRL_MAIN_JOB_ERROR_INTEGRAL build, whose policies read the integral themselves.
  bool goal_shift = Quad::obs_dim == ShiftedQuad::obs_dim;

  const std::string& judged_scenario() const {
    return judge_scenario.empty() ? scenario : judge_scenario;
  }
};

// Flags that the CLI parser cannot check: a clear error naming the flag.
void validate(const Options& options);

nasrl::env::bullet::QuadrotorConfig quad_config(const std::string& scenario);

// The training quadrotor: the evaluation's, with the training episode length and --randomize.
nasrl::env::bullet::QuadrotorConfig train_quad_config(const Options& options,
                                                      const nasrl::env::bullet::QuadrotorConfig&);

std::vector<nasrl::eval::MetricLimit> hover_limits(const Options& options);
bool hovers(const nasrl::eval::ArchitectureResult& row, const Options& options);

// One seed: trains (or resumes), evaluates, picks, fine-tunes, exports; writes every output
// into `out` and returns results.json's content (on every rank; rank 0 writes).
nlohmann::json run_search(const Options& options, nasrl::rl::PpoConfig config, const fs::path& out,
                          nasrl::core::Communicator& comm);

// Reports.
// Returns judge.template operator()<E>() for E the environment the policies are judged on:
// ShiftedQuad with --goal-shift where the build's policies read the quadrotor's 18 entries,
// otherwise Quad.
template <class Judge>
decltype(auto) with_judged_env(bool goal_shift, Judge&& judge) {
  if constexpr (Quad::obs_dim == ShiftedQuad::obs_dim)
    if (goal_shift) return judge.template operator()<ShiftedQuad>();
  return judge.template operator()<Quad>();
}

// The scripted HoverController (cascaded PD, raw observations, no goal shift) on the given
// episodes: the non-learned reference of every table.
nasrl::eval::ArchitectureResult scripted_reference(const nasrl::env::bullet::QuadrotorConfig&,
                                                   const nasrl::eval::EvalOptions& episodes,
                                                   int num_envs, int threads);
void record_trajectory(const Policy& policy, const ObsNorm& obs_norm,
                       const nasrl::env::bullet::QuadrotorConfig& config, bool goal_shift,
                       std::uint64_t start_seed, const fs::path& path);
void plot_all(const fs::path& out, bool have_curve, const std::string& trajectory_title,
              double hover_distance);
void write_seed_table(const std::vector<nlohmann::json>& results, const Options& options,
                      const fs::path& out);

}  // namespace hyperppo_quadrotor
