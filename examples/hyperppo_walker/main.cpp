// hyperppo_walker — HyperPPO (seed 000) over the 2800-architecture space on the Bullet planar
// walker, then a staged evaluation of every architecture (or an evenly spread subset,
// --eval-archs), the max / 90 / 80 / 70 / 60 / 50 % picks, the export rule (the fewest-parameter
// finalist within --min-return-fraction of the reference return and --max-fall-rate falls;
// --finetune-steps fine-tunes candidates first) and the exported policy.h. VSD vs CSD and biased
// vs uniform sampling are the flags --std-mode and --sampler.
//   hyperppo_walker --steps 20000000 --out runs/hyperppo_walker
//   hyperppo_walker --std-mode vsd --sampler uniform --out runs/vsd_uniform
//   hyperppo_walker --out runs/hyperppo_walker --resume runs/hyperppo_walker/checkpoint.ckpt
// Every PpoConfig field is a flag (--help); --config loads a PpoConfig JSON that flags override.
// Outputs in --out: config.json, walker.json, train.csv, learning_curve.png (mean training
// return), curve.csv + probe_curve.png (probe-set max/90/80 over training), architectures.csv,
// finalists.csv, survival.csv, pareto.csv, survival.png, pareto.png, results.json, policy.h,
// policy_int8.h, policy.ckpt, checkpoint.ckpt, journal/ (a killed search resumes from it).
// Data-parallel under MPI, unchanged: `mpirun -np K hyperppo_walker --env-threads 1 ...`
// (rank-specific environments, --steps counts all ranks, rank 0 writes the outputs).

#include <CLI/CLI.hpp>

#include <filesystem>
#include <iostream>
#include <string>

#include "../common/communicator.hpp"
#include "../common/help_format.hpp"
#include "../common/ppo_cli.hpp"
#include "../common/search_options.hpp"
#include "../common/stop_on_signal.hpp"
#include "../common/walker_common.hpp"
#include "job.hpp"
#include "nasrl/core/error.hpp"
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
  nasrl_examples::add_run_options(app, options);
  nasrl_examples::add_search_options(app, options);
  app.add_option("--min-return-fraction", options.min_return_fraction,
                 "export rule: at least this fraction of the reference return")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1.0, "in (0, 1)"))
      ->group("Search");
  app.add_option("--max-fall-rate", options.max_fall_rate,
                 "export rule: share of episodes that fall, at most")
      ->capture_default_str()
      ->check(CLI::Range(1e-9, 1.0, "in (0, 1]"))
      ->group("Search");
  app.add_option("--reference-return", options.reference_return,
                 "export rule's reference return, e.g. PPO 64-64's (0: the best finalist's)")
      ->capture_default_str()
      ->group("Search");
  nasrl_examples::add_finetune_options(app, options, "Search");
  app.add_flag(
         "--table-1", options.table_one,
         "Table I for the 80 % pick (min-max): its GHN estimate, fine-tuned (--finetune-steps) "
         "and PPO from scratch (fine-tuning steps, search + fine-tuning steps)")
      ->group("Search");
  app.add_option("--baseline-hidden", options.baseline_hidden,
                 "also PPO from scratch on these hidden widths (search + fine-tuning steps)")
      ->group("Search");
  app.add_option("--eval-archs", options.eval_archs,
                 "architectures evaluated after training, spread over the space (0 = all)")
      ->capture_default_str()
      ->group("Search");
  nasrl_examples::add_walker_options(app, walker);
  nasrl_examples::add_ppo_config_options(app, config);
  CLI11_PARSE(app, argc, argv);

  try {
    nasrl_examples::validate(options);
    for (int width : options.baseline_hidden)
      core::require(width >= 1, "--baseline-hidden ", width, ", expected widths >= 1");
    core::require(options.min_return_fraction > 0 && options.min_return_fraction < 1,
                  "--min-return-fraction ", options.min_return_fraction, ", expected (0, 1)");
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
