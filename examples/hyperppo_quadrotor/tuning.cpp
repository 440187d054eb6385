// PPO on one architecture of the search space: fine-tuned from the GHN's estimate, or trained from
// scratch with the same hyperparameters (the seed's Table I).

#include <chrono>

#include "../common/quad_robustness.hpp"
#include "nasrl/eval/evaluate.hpp"
#include "nasrl/eval/task_metrics.hpp"
#include "nasrl/pipeline/seed_streams.hpp"
#include "nasrl/rl/finetune.hpp"
#include "nasrl/rl/ppo.hpp"
#include "tuning.hpp"

namespace hyperppo_quadrotor {

using namespace nasrl;

namespace {

rl::PpoConfig tuning_config(const TuningJob& job, const arch::Architecture& arch) {
  rl::PpoConfig config = rl::finetune_config(job.config, arch);
  config.csv_log = job.csv_log.string();
  config.checkpoint.clear();  // minutes of training, not worth 100 MB checkpoints
  config.progress = false;
  return config;
}

// The tuning envs get their own seed stream, apart from the search's and the evaluation's.
std::uint64_t tuning_seed(const rl::PpoConfig& config) {
  return pipeline::stream_seed(config.seed, pipeline::Stream::tuning_envs);
}

Tuned train_and_confirm(const TuningJob& job, rl::Ppo<Quad>& ppo, long steps) {
  const auto start = std::chrono::steady_clock::now();
  ppo.train(steps);
  Tuned tuned{{ppo.policy(), ppo.obs_norm()}, {}, 0.0};
  tuned.train_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  tuned.row = confirm(job, tuned.candidate.policy, tuned.candidate.obs_norm);
  return tuned;
}

}  // namespace

eval::ArchitectureResult confirm(const TuningJob& job, const Policy& policy,
                                 const ObsNorm& obs_norm) {
  return with_judged_env(job.goal_shift, [&]<class E>() {
    env::VecEnv<E> envs(job.eval_envs, job.eval_seed, job.config.env_threads, job.eval_quad);
    eval::EvalOptions options;
    options.episodes = job.episodes;
    options.seed = job.eval_seed;
    return eval::evaluate_policy(policy, envs, obs_norm, options,
                                 nasrl::eval::hover_metrics_of<nasrl::env::bullet::Quadrotor>);
  });
}

Tuned finetune(const TuningJob& job, const Search& trained, const arch::Architecture& arch,
               long steps) {
  const rl::PpoConfig config = tuning_config(job, arch);
  env::VecEnv<Quad> envs(config.num_envs, tuning_seed(config), config.env_threads, job.train_quad);
  rl::Ppo<Quad> ppo(config, envs, core::Rng{tuning_seed(config)});
  rl::start_from_estimate(ppo, trained, arch, job.log_std);
  return train_and_confirm(job, ppo, steps);
}

Tuned from_scratch(const TuningJob& job, const arch::Architecture& arch, long steps) {
  const rl::PpoConfig config = tuning_config(job, arch);
  env::VecEnv<Quad> envs(config.num_envs, tuning_seed(config), config.env_threads, job.train_quad);
  rl::Ppo<Quad> ppo(config, envs, core::Rng{tuning_seed(config)});
  return train_and_confirm(job, ppo, steps);
}

}  // namespace hyperppo_quadrotor
