#pragma once
// The walker search's trainer and PPO on single architectures (fine-tuning from the GHN's
// estimate, from scratch); only the translation units that train include this (and with it the
// GHN).

#include <cstdint>

#include "job.hpp"
#include "nasrl/eval/table.hpp"
#include "nasrl/nn/dynamic_mlp.hpp"
#include "nasrl/pipeline/export_decision.hpp"
#include "nasrl/rl/hyper_ppo.hpp"

namespace hyperppo_walker {

using Search = nasrl::rl::HyperPpo<nasrl::env::bullet::Walker>;

// What the walker search judges and exports: a policy and the observation normaliser it reads.
struct Walkable {
  nasrl::nn::DynamicMlp<float, nasrl::nn::Relu> policy;
  nasrl::core::RunningNorm<nasrl::env::bullet::Walker::obs_dim> obs_norm;
};

struct TuningJob {
  nasrl::rl::PpoConfig config;  // the search's
  nasrl::env::bullet::WalkerConfig walker;
  int eval_envs = 128;
  int episodes = 100;
  std::uint64_t eval_seed = 0;
};

// PPO on `arch` for `steps` env steps from where `trained` left it (rl::start_from_estimate),
// judged on the job's episodes.
nasrl::pipeline::Trained<Walkable> finetune(const TuningJob& job, const Search& trained,
                                            const nasrl::arch::Architecture& arch, long steps);
// PPO on `arch` from scratch, with the search's hyperparameters, judged on the job's episodes.
nasrl::pipeline::Trained<Walkable> from_scratch(const TuningJob& job,
                                                const nasrl::arch::Architecture& arch, long steps);
// `walkable` on the job's episodes.
nasrl::eval::ArchitectureResult confirm(const TuningJob& job, const Walkable& walkable);

}  // namespace hyperppo_walker
