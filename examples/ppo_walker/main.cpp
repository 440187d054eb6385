// ppo_walker — regular PPO with one fixed MLP on the Bullet planar walker (BipedalWalker's 14
// non-lidar inputs): the baseline that HyperPPO, DARTS and the sparse policies are compared with.
//   ppo_walker --policy-hidden 64 64 --steps 5000000 --out runs/ppo_walker
//   ppo_walker --out runs/ppo_walker --resume runs/ppo_walker/checkpoint.ckpt --steps 10000000
// Every PpoConfig field is a flag (--help); --config loads a PpoConfig JSON that flags override.
// Outputs in --out: config.json, walker.json, train.csv, learning_curve.png, results.json
// (deterministic evaluation: mean return, fall rate, distance walked), checkpoint.ckpt.
// Data-parallel under MPI, unchanged: `mpirun -np K ppo_walker --env-threads 1 ...` (rank-specific
// environments, --steps counts all ranks, rank 0 writes the outputs).

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <chrono>
#include <filesystem>
#include <iostream>
#include <string>

#include "nasrl/env/bullet/walker.hpp"
#include "nasrl/eval/evaluate.hpp"
#include "nasrl/eval/task_metrics.hpp"
#include "nasrl/rl/config_json.hpp"
#include "nasrl/rl/ppo.hpp"

#include "../common/communicator.hpp"
#include "../common/help_format.hpp"
#include "../common/ppo_cli.hpp"
#include "../common/stop_on_signal.hpp"
#include "../common/walker_common.hpp"

namespace fs = std::filesystem;
using namespace nasrl;
using env::bullet::Walker;

int main(int argc, char** argv) {
  nasrl_examples::JobCommunicator job(argc, argv);
  core::Communicator& comm = job.get();
  const bool root = comm.is_root();
  rl::PpoConfig config;
  env::bullet::WalkerConfig walker;
  long steps = 5'000'000;
  std::string out_dir = "out/ppo_walker", resume, config_json;
  int eval_episodes = 20;
  // --config gives the base values; every flag on the command line then overrides its field.
  if (!nasrl_examples::load_config_flag(argc, argv, config, config_json, comm, "ppo_walker"))
    return 1;
  CLI::App app{"Regular PPO with a fixed MLP policy on the Bullet planar walker."};
  nasrl_examples::use_help_format(app);
  app.add_option("--config", config_json, "PpoConfig JSON (flags override it)")->group("Run");
  app.add_option("--steps", steps, "environment steps (in all, a resumed run included)")
      ->capture_default_str()
      ->group("Run");
  app.add_option("--out", out_dir, "output folder")->capture_default_str()->group("Run");
  app.add_option("--resume", resume, "continue from this checkpoint")->group("Run");
  app.add_option("--eval-episodes", eval_episodes, "evaluation episodes")
      ->capture_default_str()
      ->group("Evaluation");
  nasrl_examples::add_walker_options(app, walker);
  nasrl_examples::add_ppo_config_options(app, config);
  CLI11_PARSE(app, argc, argv);

  try {
    const fs::path out = out_dir;
    if (root) fs::create_directories(out);
    nasrl_examples::default_outputs_to(app, out, config);
    if (root) rl::save_config(config, out / "config.json");
    if (root) nasrl_examples::write_walker_config(out / "walker.json", walker);

    env::VecEnv<Walker> envs(config.num_envs, core::rank_seed(config.seed, comm.rank()),
                             config.env_threads, walker);
    rl::Ppo<Walker> ppo(config, envs, core::Rng{config.seed});
    if (comm.size() > 1) ppo.distribute(comm);
    if (!resume.empty()) {
      ppo.load_checkpoint(resume);
      if (root)
        std::cerr << "ppo_walker: resumed at iteration " << ppo.iteration() << ", "
                  << ppo.env_steps() << " env steps\n";
    }
    const auto start = std::chrono::steady_clock::now();
    {
      const nasrl_examples::StopOnSignal stop(comm.size() == 1);
      ppo.train(steps, [&](const rl::IterationStats&) { stop.poll(ppo); });
      stop.finish(ppo, "ppo_walker");
    }
    const double train_seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (!root) return 0;  // rank 0 alone evaluates and writes the results

    env::VecEnv<Walker> eval_envs(eval_episodes, config.seed + 1000, config.env_threads, walker);
    eval::EvalOptions options;
    options.episodes = eval_episodes;
    options.seed = config.seed + 2000;
    const auto row =
        eval::evaluate_policy(ppo.policy(), eval_envs, ppo.obs_norm(), options,
                              nasrl::eval::walker_metrics<nasrl::env::bullet::WalkerInfo>);
    const nlohmann::json results{{"arch", row.arch},
                                 {"params", row.params},
                                 {"env_steps", ppo.env_steps()},
                                 {"train_seconds", train_seconds},
                                 {"eval_episodes", eval_episodes},
                                 {"mean_return", row.mean_return},
                                 {"std_return", row.std_return},
                                 {"fall_rate", row.metrics.at("fall")},
                                 {"mean_x_distance", row.metrics.at("x_distance")}};
    nasrl_examples::write_text(out / "results.json", results.dump(2) + "\n");
    std::cout << results.dump(2) << "\n";
    nasrl_examples::plot_training_curve(config.csv_log, out / "learning_curve.png",
                                        out / "curve.gp", "PPO " + row.arch + " on the walker");
  } catch (const nasrl_examples::StoppedBySignal& stopped) {
    std::cout << stopped.message << std::endl;
    return 0;
  } catch (const std::exception& error) {
    if (comm.size() > 1) comm.abort(error.what());
    std::cerr << "ppo_walker: " << error.what() << "\n";
    return 1;
  }
  return 0;
}
