// hyperppo_walker — HyperPPO (seed 000) over the 2800-architecture space on the Bullet planar
// walker, then every architecture (or an evenly spread subset, --eval-archs) evaluated, the
// max / 90 / 80 / 70 / 60 / 50 % picks made and a results table written. VSD vs CSD and biased
// vs uniform sampling are the flags --std-mode and --sampler.
//   hyperppo_walker --steps 20000000 --out runs/hyperppo_walker
//   hyperppo_walker --std-mode vsd --sampler uniform --out runs/vsd_uniform
//   hyperppo_walker --out runs/hyperppo_walker --resume runs/hyperppo_walker/checkpoint.ckpt
// Every PpoConfig field is a flag (--help); --config loads a PpoConfig JSON that flags override.
// Outputs in --out: config.json, walker.json, train.csv, learning_curve.png (mean training
// return), curve.csv + probe_curve.png (probe-set max/90/80 over training), architectures.csv,
// survival.csv, pareto.csv, survival.png, pareto.png, results.json, checkpoint.ckpt.
// Data-parallel under MPI, unchanged: `mpirun -np K hyperppo_walker --env-threads 1 ...`
// (rank-specific environments, --steps counts all ranks, rank 0 writes the outputs).

#include <CLI/CLI.hpp>

#include <filesystem>
#include <iostream>
#include <string>

#include "../common/communicator.hpp"
#include "../common/help_format.hpp"
#include "../common/ppo_cli.hpp"
#include "../common/stop_on_signal.hpp"
#include "../common/walker_common.hpp"
#include "job.hpp"
#include "nasrl/rl/config_json.hpp"

namespace fs = std::filesystem;
using namespace nasrl;

int main(int argc, char** argv) {
  nasrl_examples::JobCommunicator job(argc, argv);
  core::Communicator& comm = job.get();
  const bool root = comm.is_root();
  rl::PpoConfig config;
  config.checkpoint_every = 100;  // a HyperPPO checkpoint is ~100 MB (GHN + Adam moments)
  env::bullet::WalkerConfig walker;
  hyperppo_walker::Options options;
  // --config gives the base values; every flag on the command line then overrides its field.
  if (!nasrl_examples::load_config_flag(argc, argv, config, options.config_json, comm,
                                        "hyperppo_walker"))
    return 1;

  CLI::App app{
      "HyperPPO on the Bullet planar walker: train every architecture of the search space at "
      "once, evaluate them, pick the smallest good ones."};
  nasrl_examples::use_help_format(app);
  app.add_option("--config", options.config_json, "PpoConfig JSON (flags override it)")
      ->group("Run");
  app.add_option("--steps", options.steps, "environment steps (in all, a resumed run included)")
      ->capture_default_str()
      ->group("Run");
  app.add_option("--out", options.out, "output folder")->capture_default_str()->group("Run");
  app.add_option("--resume", options.resume, "continue from this checkpoint")->group("Run");
  app.add_option("--eval-episodes", options.eval_episodes, "evaluation episodes per architecture")
      ->capture_default_str()
      ->group("Search");
  app.add_option("--eval-archs", options.eval_archs,
                 "architectures evaluated after training, spread over the space (0 = all)")
      ->capture_default_str()
      ->group("Search");
  app.add_option("--eval-envs", options.eval_envs, "environments of the evaluation")
      ->capture_default_str()
      ->group("Search");
  app.add_option("--probe-archs", options.probe_archs,
                 "architectures evaluated during training for the probe curve (0 = none)")
      ->capture_default_str()
      ->group("Search");
  app.add_option("--probe-every", options.probe_every, "iterations between probe evaluations")
      ->capture_default_str()
      ->group("Search");
  nasrl_examples::add_walker_options(app, walker);
  nasrl_examples::add_ppo_config_options(app, config);
  CLI11_PARSE(app, argc, argv);

  try {
    const fs::path out = options.out;
    if (root) fs::create_directories(out);
    nasrl_examples::default_outputs_to(app, out, config);
    if (root) rl::save_config(config, out / "config.json");
    if (root) nasrl_examples::write_walker_config(out / "walker.json", walker);

    return hyperppo_walker::run_search(options, config, walker, out, comm);
  } catch (const nasrl_examples::StoppedBySignal& stopped) {
    std::cout << stopped.message << std::endl;
    return 0;
  } catch (const std::exception& error) {
    if (comm.size() > 1) comm.abort(error.what());
    std::cerr << "hyperppo_walker: " << error.what() << "\n";
    return 1;
  }
}
