// darts_pendulum — the RL-DARTS study of darts_walker (examples/common/darts_study.hpp) on
// Pendulum swing-up with narrow cells (width 8, one input per node). There a cell's ops decide
// whether it can swing up at all (a cell of skips and linear maps cannot), where on the walker and
// the quadrotor almost every cell learned the task (docs/darts.md, "Issue 20"). Returns are of
// 200-step episodes.
//   darts_pendulum --methods cells mlp --seeds 1 2 3 --out out/dp   (does architecture matter?)
//   darts_pendulum --methods darts random --seeds 1 2 3 --out out/dp
//   darts_pendulum --summarize --out out/dp

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <map>
#include <string>
#include <vector>

#include "../common/darts_study.hpp"
#include "nasrl/env/pendulum.hpp"

namespace {

using namespace nasrl;

struct PendulumTask {
  using Env = env::Pendulum;
  static constexpr const char* program = "darts_pendulum";
  env::PendulumConfig train_env, eval_env;

  // docs/darts.md's Pendulum study: width-8 cells with one input per node (K = 1: a cell of
  // parameter-free ops on its path cannot swing up, so more of the random cells fail than with
  // K = 2), every training 300 k env steps; random search's 10 candidates 30 k each, the
  // supernet search's 300 k; 100 evaluation episodes.
  void study_defaults(nasrl_examples::darts_study::Options& options) const {
    options.width = 8;
    options.keep = 1;
    options.search_steps = 300'000;
    options.retrain_steps = 300'000;
    options.candidate_steps = 30'000;
    options.eval_episodes = 100;
  }
  // bench_ppo's Pendulum settings (PPO there reaches -200 in ~120 k steps with a 64-64 MLP).
  rl::PpoConfig ppo_defaults() const {
    rl::PpoConfig config;
    config.num_envs = 16;
    config.rollout_steps = 128;
    config.env_threads = 1;
    config.epochs = 2;
    config.minibatches = 4;
    config.learning_rate = 1e-3;
    config.gamma = 0.95;
    config.value_clip = 0.0;
    config.policy_hidden = {64, 64};
    return config;
  }
  void add_options(CLI::App&) {}
  void finish_options() {}
  static std::map<std::string, double> metrics(const std::vector<Env::Info>&) { return {}; }
  nlohmann::json env_json() const {
    return {{"env", "pendulum"}, {"max_episode_steps", eval_env.max_episode_steps}};
  }
};

}  // namespace

int main(int argc, char** argv) {
  return nasrl_examples::darts_study::run_study(
      argc, argv, PendulumTask{},
      "RL-DARTS on Pendulum swing-up (default: width-8 cells, one input per node): supernet search "
      "with PPO, "
      "discretisation, retraining; against a fixed MLP and random search with the same env "
      "steps.");
}
