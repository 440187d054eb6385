// darts_walker — RL-DARTS on the Bullet walker (seed 001 §3, docs/darts.md): (1) a supernet
// policy (α and θ trained jointly by PPO), (2) discretisation δ(α) into a small cell, (3)
// retraining that cell from scratch; against (a) the fixed 64-64 MLP and (b) random search over
// discrete cells within the supernet search's env steps, its best cell retrained like DARTS'
// cell; (c) `--methods cells`: the spread of fixed random cells across seeds. The study code is
// examples/common/darts_study.hpp (darts_quadrotor and darts_pendulum run it on the quadrotor and
// Pendulum).
//   darts_walker --methods cells darts random mlp --seeds 1 2 3 --out out/dw   (docs/darts.md)
//   darts_walker --seeds 1 --search-steps 300000 --retrain-steps 300000 --candidate-steps 75000
// The methods of one seed can run in separate processes (--methods); --summarize then reads every
// seed folder and writes table.md/csv (with the cells' spread), spread.csv/png,
// learning_curves.png, alpha_weights.png and cell.dot (first seed). A finished method of a seed is
// skipped; every training phase checkpoints beside its CSV (every --checkpoint-every iterations and
// on Ctrl-C / SIGTERM, which stop the study after the current iteration) and the same command
// resumes it bitwise.

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <map>
#include <string>
#include <vector>

#include "../common/darts_study.hpp"
#include "../common/walker_common.hpp"
#include "nasrl/env/bullet/walker.hpp"
#include "nasrl/eval/task_metrics.hpp"

namespace {

using namespace nasrl;

struct WalkerTask {
  using Env = env::bullet::Walker;
  static constexpr const char* program = "darts_walker";
  env::bullet::WalkerConfig train_env, eval_env;

  // docs/darts.md's walker study at equal env steps (2 M search, 10 candidates of 200 k, every
  // training 2 M): the Options defaults, judged on 100 evaluation episodes.
  void study_defaults(nasrl_examples::darts_study::Options& options) const {
    options.eval_episodes = 100;
  }
  rl::PpoConfig ppo_defaults() const {
    rl::PpoConfig config;
    config.num_envs = 16;
    config.rollout_steps = 256;
    config.env_threads = 1;
    config.epochs = 5;
    config.minibatches = 4;
    config.learning_rate = 1e-3;
    config.lr_schedule = core::Schedule::linear;
    config.gamma = 0.99;
    config.gae_lambda = 0.95;
    config.policy_hidden = {64, 64};
    return config;
  }
  void add_options(CLI::App& app) { nasrl_examples::add_walker_options(app, train_env); }
  void finish_options() { eval_env = train_env; }
  static std::map<std::string, double> metrics(const std::vector<Env::Info>& infos) {
    return nasrl::eval::walker_metrics(infos);
  }
  nlohmann::json env_json() const {
    return {{"env", "walker"},
            {"terrain_roughness", train_env.terrain_roughness},
            {"physics_substeps", train_env.physics_substeps},
            {"max_episode_steps", train_env.max_episode_steps}};
  }
};

}  // namespace

int main(int argc, char** argv) {
  return nasrl_examples::darts_study::run_study(
      argc, argv, WalkerTask{},
      "RL-DARTS on the Bullet walker: supernet search with PPO, discretisation, retraining; "
      "against a fixed MLP and random search with the same env steps.");
}
