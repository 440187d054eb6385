// PPO on one architecture of the walker's search space: fine-tuned from the GHN's estimate, or
// trained from scratch with the same hyperparameters (the seed's Table I).

#include "tuning.hpp"

#include <chrono>

#include "../common/walker_common.hpp"
#include "nasrl/eval/evaluate.hpp"
#include "nasrl/eval/task_metrics.hpp"
#include "nasrl/pipeline/seed_streams.hpp"
#include "nasrl/rl/finetune.hpp"
#include "nasrl/rl/ppo.hpp"

namespace hyperppo_walker {

using namespace nasrl;
using env::bullet::Walker;

eval::ArchitectureResult confirm(const TuningJob& job, const Walkable& walkable) {
  env::VecEnv<Walker> envs(job.eval_envs, job.eval_seed, job.config.env_threads, job.walker);
  eval::EvalOptions options;
  options.episodes = job.episodes;
  options.seed = job.eval_seed;
  return eval::evaluate_policy(walkable.policy, envs, walkable.obs_norm, options,
                               nasrl::eval::walker_metrics<nasrl::env::bullet::WalkerInfo>);
}

namespace {

// PPO on `arch` with the search's hyperparameters on its own env seed stream, started by
// `start` (from the GHN's estimate, or left as initialised), trained and judged.
template <class Start>
pipeline::Trained<Walkable> train_one(const TuningJob& job, const arch::Architecture& arch,
                                      long steps, Start&& start) {
  rl::PpoConfig config = rl::finetune_config(job.config, arch);
  config.csv_log.clear();
  config.checkpoint.clear();  // minutes of training, not worth a checkpoint
  config.progress = false;
  const std::uint64_t seed = pipeline::stream_seed(config.seed, pipeline::Stream::tuning_envs);
  env::VecEnv<Walker> envs(config.num_envs, seed, config.env_threads, job.walker);
  rl::Ppo<Walker> ppo(config, envs, core::Rng{seed});
  start(ppo);
  const auto begin = std::chrono::steady_clock::now();
  ppo.train(steps);
  pipeline::Trained<Walkable> trained{{ppo.policy(), ppo.obs_norm()}, {}, 0.0};
  trained.train_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
  trained.row = confirm(job, trained.candidate);
  return trained;
}

}  // namespace

pipeline::Trained<Walkable> finetune(const TuningJob& job, const Search& trained,
                                     const arch::Architecture& arch, long steps) {
  return train_one(job, arch, steps,
                   [&](rl::Ppo<Walker>& ppo) { rl::start_from_estimate(ppo, trained, arch); });
}

pipeline::Trained<Walkable> from_scratch(const TuningJob& job, const arch::Architecture& arch,
                                         long steps) {
  return train_one(job, arch, steps, [](rl::Ppo<Walker>&) {});
}

}  // namespace hyperppo_walker
