// darts_quadrotor — the RL-DARTS study of darts_walker (examples/common/darts_study.hpp) on the
// Bullet quadrotor; by default docs/darts.md's hover study with cells of width 4 (164-284
// parameters, the size nasrl exports to the Crazyflie). Returns, the distance to the goal over
// the last 5 s and the crash rate are of 15 s evaluation episodes; training episodes are
// --train-episode-seconds long. --scenario bezier (or lissajous) tracks a moving goal.
//   darts_quadrotor --methods cells mlp --seeds 1 2 3 --out out/dq   (does architecture matter?)
//   darts_quadrotor --methods darts random --seeds 1 2 3 --out out/dq
//   darts_quadrotor --summarize --out out/dq

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <map>
#include <string>
#include <vector>

#include "../common/darts_study.hpp"
#include "../common/quad_robustness.hpp"
#include "nasrl/env/bullet/quadrotor.hpp"
#include "nasrl/eval/task_metrics.hpp"

namespace {

using namespace nasrl;

struct QuadrotorTask {
  using Env = env::bullet::Quadrotor;
  static constexpr const char* program = "darts_quadrotor";
  env::bullet::QuadrotorConfig train_env, eval_env;
  std::string scenario = "static_goal";
  // Short training episodes (truncated, bootstrapped) for many starts per iteration, as in
  // ppo_quadrotor; evaluation keeps the 15 s episode.
  double train_episode_seconds = 2.0;

  // docs/darts.md's hover study: every training 5 M env steps; random search's 10 candidates
  // 0.5 M each, the supernet search's 5 M; 100 evaluation episodes.
  void study_defaults(nasrl_examples::darts_study::Options& options) const {
    options.width = 4;
    options.search_steps = 5'000'000;
    options.retrain_steps = 5'000'000;
    options.candidate_steps = 500'000;
    options.eval_episodes = 100;
  }
  rl::PpoConfig ppo_defaults() const { return {}; }  // the quadrotor's PPO settings
  void add_options(CLI::App& app) {
    app.add_option("--scenario", scenario, "static_goal, dynamic_goal, lissajous or bezier")
        ->capture_default_str()
        ->group("Quadrotor");
    app.add_option("--train-episode-seconds", train_episode_seconds,
                   "length of training episodes (evaluation episodes stay 15 s)")
        ->capture_default_str()
        ->group("Quadrotor");
  }
  void finish_options() {
    eval_env = env::bullet::QuadrotorConfig::only(env::bullet::parse_scenario(scenario));
    train_env = eval_env;
    train_env.episode_seconds = train_episode_seconds;
  }
  static std::map<std::string, double> metrics(const std::vector<Env::Info>& infos) {
    return nasrl::eval::hover_metrics(infos, nasrl::env::bullet::Quadrotor::control_dt);
  }
  nlohmann::json env_json() const {
    return {{"env", "quadrotor"},
            {"scenario", scenario},
            {"train_episode_seconds", train_episode_seconds},
            {"eval_episode_seconds", eval_env.episode_seconds}};
  }
};

}  // namespace

int main(int argc, char** argv) {
  return nasrl_examples::darts_study::run_study(
      argc, argv, QuadrotorTask{},
      "RL-DARTS on the Bullet quadrotor (default: hovering, width-4 cells): supernet search "
      "with PPO, discretisation, retraining; against a fixed MLP and random search with the same "
      "env steps.");
}
