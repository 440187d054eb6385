#pragma once
// hyperppo_walker's parts: the command line (main.cpp), the search (search.cpp) and fine-tuning
// (tuning.cpp), so that a 2-core build compiles the trainers side by side.

#include <filesystem>
#include <string>
#include <vector>

#include "nasrl/core/communicator.hpp"
#include "nasrl/env/bullet/walker.hpp"
#include "nasrl/rl/config.hpp"

namespace hyperppo_walker {

struct Options {
  long steps = 20'000'000;
  std::string out = "out/hyperppo_walker";
  std::string resume;
  std::string config_json;
  // Staged evaluation: every evaluated architecture on eval_episodes, then the stage_keep[k] best
  // of each size class on stage_episodes[k] fresh episodes (the quadrotor main job's stages).
  int eval_episodes = 2;
  std::vector<int> stage_episodes = {20, 100};
  std::vector<int> stage_keep = {8, 3};
  double classes_per_octave = 2.0;
  int eval_archs = 0;  // 0 = the whole space
  // The export rule: the fewest-parameter finalist with at least min_return_fraction of the
  // reference return (reference_return; 0: the best finalist's) and at most max_fall_rate falls.
  double min_return_fraction = 0.9;
  double max_fall_rate = 0.05;
  double reference_return = 0.0;
  long finetune_steps = 0;  // PPO steps per fine-tuned candidate (0: the GHN's estimates only)
  int finetune_candidates = 4;
  int eval_envs = 128;
  // Table I (the seed's) for the 80 % pick by min-max: its GHN estimate, fine-tuned for
  // finetune_steps, and PPO from scratch; with baseline_hidden, PPO from scratch on those hidden
  // widths too. All on the confirmation episodes.
  bool table_one = false;
  std::vector<int> baseline_hidden;
  int probe_archs = 8;
  int probe_every = 40;  // iterations
};

// Trains, evaluates, picks and writes every output into `out` (rank 0 writes); returns the
// process's exit code.
int run_search(const Options& options, const nasrl::rl::PpoConfig& config,
               const nasrl::env::bullet::WalkerConfig& walker, const std::filesystem::path& out,
               nasrl::core::Communicator& comm);

}  // namespace hyperppo_walker
