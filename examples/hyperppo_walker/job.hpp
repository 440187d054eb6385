#pragma once
// hyperppo_walker's parts: the command line (main.cpp) and the search (search.cpp), so that the
// GHN is compiled in one translation unit only.

#include <filesystem>
#include <string>

#include "nasrl/core/communicator.hpp"
#include "nasrl/env/bullet/walker.hpp"
#include "nasrl/rl/config.hpp"

namespace hyperppo_walker {

struct Options {
  long steps = 20'000'000;
  std::string out = "out/hyperppo_walker";
  std::string resume;
  std::string config_json;
  int eval_episodes = 2;
  int eval_archs = 0;  // 0 = the whole space
  int eval_envs = 128;
  int probe_archs = 8;
  int probe_every = 40;  // iterations
};

// Trains, evaluates, picks and writes every output into `out` (rank 0 writes); returns the
// process's exit code.
int run_search(const Options& options, const nasrl::rl::PpoConfig& config,
               const nasrl::env::bullet::WalkerConfig& walker, const std::filesystem::path& out,
               nasrl::core::Communicator& comm);

}  // namespace hyperppo_walker
