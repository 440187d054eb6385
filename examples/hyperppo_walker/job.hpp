#pragma once
// hyperppo_walker's parts: the command line (main.cpp), the search (search.cpp) and fine-tuning
// (tuning.cpp), so that a 2-core build compiles the trainers side by side.

#include <filesystem>
#include <string>
#include <vector>

#include "../common/search_options.hpp"
#include "nasrl/core/communicator.hpp"
#include "nasrl/env/bullet/walker.hpp"
#include "nasrl/rl/config.hpp"

namespace hyperppo_walker {

// The shared run and search flags (steps, out, resume, config, stages, probe curve,
// fine-tuning steps and candidates) with the walker's defaults, then its own.
struct Options : nasrl_examples::SearchOptions {
  Options() { out = "out/hyperppo_walker"; }
  int eval_archs = 0;  // 0 = the whole space
  // The export rule: the fewest-parameter finalist with at least min_return_fraction of the
  // reference return (reference_return; 0: the best finalist's) and at most max_fall_rate falls.
  double min_return_fraction = 0.9;
  double max_fall_rate = 0.05;
  double reference_return = 0.0;
  // Table I (the seed's) for the 80 % pick by min-max: its GHN estimate, fine-tuned for
  // finetune_steps, and PPO from scratch; with baseline_hidden, PPO from scratch on those hidden
  // widths too. All on the episodes the fine-tuned candidates are judged on.
  bool table_one = false;
  std::vector<int> baseline_hidden;
};

// Trains, evaluates, picks and writes every output into `out` (rank 0 writes); returns the
// process's exit code.
int run_search(const Options& options, const nasrl::rl::PpoConfig& config,
               const nasrl::env::bullet::WalkerConfig& walker, const std::filesystem::path& out,
               nasrl::core::Communicator& comm);

}  // namespace hyperppo_walker
