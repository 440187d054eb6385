// hyperppo_quadrotor — the main job (seed 000 §IV-B/IV-D): HyperPPO over the 2800-architecture
// space on the Bullet Crazyflie quadrotor, a staged evaluation of every architecture (all on a
// few episodes, the best of each size class on more, the finalists on 100 fresh ones), the
// paper's max / 90 ... 50 % picks, the export rule (the fewest-parameter policy that hovers,
// optionally after PPO fine-tuning), plots, and the exported C header.
//   hyperppo_quadrotor                        # defaults: static goal, CSD, ~30 min on 2 cores
//   hyperppo_quadrotor --seeds 3 --baseline   # seeds 42, 43, 44 and one table (seeds.md)
//   hyperppo_quadrotor --scenario mix --std vsd --steps 50000000 --out runs/mix
// Outputs in --out (with --seeds, in --out/seed_<s> each): config.json, train.csv, curve.csv,
// architectures.csv (every architecture's row of the last stage it reached), finalists.csv,
// survival.csv, pareto.csv, results.json, trajectory.csv, *.png (gnuplot), policy.h and
// policy_int8.h (the exported pick as C, float and int8), policy.ckpt (deploy::load_policy),
// checkpoint.ckpt (resume with --resume; --seeds resumes each seed from its own checkpoint and
// skips a seed whose results.json is complete).
// Data-parallel over MPI, unchanged: `mpirun -np 2 hyperppo_quadrotor --threads 1` (each rank
// steps --envs environments of its own; --steps counts all ranks; the evaluation is split across
// ranks; rank 0 fine-tunes and writes the outputs).

#include <CLI/CLI.hpp>

#include <cmath>
#include <fstream>
#include <iostream>
#include <optional>

#include "../common/communicator.hpp"
#include "../common/help_format.hpp"
#include "../common/ppo_cli.hpp"
#include "../common/quad_robustness.hpp"
#include "../common/stop_on_signal.hpp"
#include "job.hpp"
#include "nasrl/arch/search_space.hpp"
#include "nasrl/eval/evaluate.hpp"
#include "nasrl/rl/config_json.hpp"

using namespace nasrl;
using namespace hyperppo_quadrotor;

namespace hyperppo_quadrotor {

env::bullet::QuadrotorConfig quad_config(const std::string& scenario) {
  if (scenario == "mix") return {};  // HyperPPO's even mixture of the four scenarios
  for (auto s : env::bullet::all_scenarios)
    if (scenario == env::bullet::scenario_name(s)) return env::bullet::QuadrotorConfig::only(s);
  core::fail("--scenario '", scenario,
             "' is unknown, expected static_goal, dynamic_goal, lissajous, bezier or mix");
}

env::bullet::QuadrotorConfig train_quad_config(const Options& options,
                                               const env::bullet::QuadrotorConfig& quad) {
  env::bullet::QuadrotorConfig train = options.randomize ? nasrl_examples::randomized(quad) : quad;
  train.episode_seconds = options.train_episode_seconds;
  return train;
}

std::vector<eval::MetricLimit> hover_limits(const Options& options) {
  return {{"distance_last_5s", options.hover_distance}, {"crash", options.max_crash_rate}};
}

bool hovers(const eval::ArchitectureResult& row, const Options& options) {
  return eval::within(row, hover_limits(options));
}

void validate(const Options& o) {
  // An Error from a value's own parser, rethrown naming the flag that gave the value.
  const auto naming_flag = [](const char* flag, auto&& check) {
    try {
      check();
    } catch (const Error& error) {
      core::fail(flag, ": ", error.what());
    }
  };
  const auto positive = [](double value, const char* flag, const char* expected) {
    core::require(std::isfinite(value) && value > 0, flag, " ", value, ", expected ", expected);
  };
  nasrl_examples::validate(o);
  quad_config(o.scenario);
  naming_flag("--judge-scenario", [&] { quad_config(o.judged_scenario()); });
  core::require(o.seeds >= 1, "--seeds ", o.seeds, ", expected >= 1");
  positive(o.hover_distance, "--hover-distance", "a distance in (0, inf) metres");
  positive(o.max_crash_rate, "--max-crash-rate", "a rate in (0, inf)");
  core::require(o.finetune_log_std == "initial" || o.finetune_log_std == "search",
                "--finetune-log-std '", o.finetune_log_std, "', expected initial or search");
  for (const auto& text : o.finetune_archs)
    naming_flag("--finetune-archs", [&] { arch::Architecture::parse(text); });
  positive(o.train_episode_seconds, "--train-episode-seconds", "a duration > 0");
  core::require(o.airframes >= 0, "--airframes ", o.airframes, ", expected >= 0 (0: none)");
  core::require(o.airframe_episodes >= 1, "--airframe-episodes ", o.airframe_episodes,
                ", expected >= 1");
  core::require(!o.goal_shift || Quad::obs_dim == env::bullet::Quadrotor::obs_dim,
                "--goal-shift with a build observing the error integral (", Quad::obs_dim,
                " inputs), expected the quadrotor's 18");
  core::require(std::isfinite(o.robust_distance) && o.robust_distance >= 0, "--robust-distance ",
                o.robust_distance, ", expected a distance in [0, inf) metres (0: not required)");
  core::require(o.robust_distance == 0 || o.airframes >= 1, "--robust-distance ", o.robust_distance,
                " with --airframes 0, expected airframes to judge on");
  core::require(!o.evaluate_only || !o.resume.empty(),
                "--evaluate-only without --resume, expected the checkpoint to judge");
  core::require(o.export_arch.empty() || !o.resume.empty(), "--export-arch ", o.export_arch,
                " without --resume, expected the checkpoint whose GHN estimates it");
  if (!o.export_arch.empty())
    naming_flag("--export-arch", [&] { arch::Architecture::parse(o.export_arch); });
  core::require(o.space_depths.size() == 2 && o.space_depths[0] >= 1 &&
                    o.space_depths[0] <= o.space_depths[1] && o.space_depths[1] <= 4,
                "--space-depths ", o.space_depths.front(), " ", o.space_depths.back(),
                ", expected MIN MAX with 1 <= MIN <= MAX <= 4 (the critic's architecture "
                "encoding holds 4 layers)");
  naming_flag("--space-widths", [&] { static_cast<void>(o.search_space()); });
  if (!o.judge_archs.empty()) {
    const auto space = o.search_space();
    for (const auto& text : o.judge_archs)
      naming_flag("--judge-archs",
                  [&] { static_cast<void>(space.index_of(arch::Architecture::parse(text))); });
  }
  for (long at : o.keep_checkpoints)
    core::require(at > 0, "--keep-checkpoints ", at, ", expected env steps > 0");
  core::require(o.seeds == 1 || o.resume.empty(), "--resume with --seeds ", o.seeds,
                ", expected --seeds 1 (--seeds resumes each "
                "seed from its own folder)");
}

}  // namespace hyperppo_quadrotor

namespace {

// A seed's finished results (results.json of this format), if its folder has them.
std::optional<nlohmann::json> finished_results(const fs::path& folder) {
  std::ifstream in(folder / "results.json");
  if (!in) return std::nullopt;
  const auto json = nlohmann::json::parse(in, nullptr, false);
  if (json.is_discarded() || !json.contains("format") || json["format"] != 2) return std::nullopt;
  return json;
}

}  // namespace

int main(int argc, char** argv) {
  nasrl_examples::JobCommunicator job(argc, argv);
  core::Communicator& comm = job.get();
  rl::PpoConfig config;
  config.num_envs = 128;
  config.rollout_steps = 64;
  config.env_threads = 2;
  config.meta_batch = 16;
  // One log-std per architecture (VSD): with the seed's shared one (CSD) the large architectures
  // shrink it until the small ones no longer explore, and their estimates never learn to hover
  // (docs/results/flagship.md, "Why the small estimates did not fly").
  config.std_mode = rl::StdMode::vsd;
  // rl_games' KL-adaptive learning rate instead of the linear decay, under which a seed could
  // fail to learn after early KL spikes (README, "The main job").
  config.kl_adaptive = true;
  config.checkpoint_every = 100;  // a HyperPPO checkpoint is ~100 MB (GHN + Adam moments)
  Options options;
  // --config gives the base values; every flag on the command line then overrides its field.
  if (!nasrl_examples::load_config_flag(argc, argv, config, options.config_json, comm,
                                        "hyperppo_quadrotor"))
    return 1;

  CLI::App app{
      "HyperPPO on the Bullet quadrotor: train every architecture of the search space, "
      "evaluate all, pick the smallest good ones, export the 80 % policy."};
  nasrl_examples::use_help_format(app);
  nasrl_examples::add_run_options(app, options);
  app.add_option("--scenario", options.scenario,
                 "static_goal, dynamic_goal, lissajous, bezier, or mix (all four)")
      ->capture_default_str()
      ->group("Quadrotor");
  app.add_option("--space-widths", options.space_widths,
                 "hidden widths of the search space's architectures")
      ->capture_default_str()
      ->group("Search");
  app.add_option("--space-depths", options.space_depths,
                 "fewest and most hidden layers of the search space's architectures (MIN MAX)")
      ->expected(2)
      ->capture_default_str()
      ->group("Search");
  app.add_option("--judge-scenario", options.judge_scenario,
                 "judge every policy on this scenario instead (training stays on --scenario)")
      ->group("Evaluation");
  app.add_flag("--evaluate-only", options.evaluate_only,
               "no training: judge the --resume checkpoint's estimates (e.g. with --judge-"
               "scenario) into --out")
      ->group("Run");
  app.add_option("--judge-archs", options.judge_archs,
                 "also judge these architectures of the space (e.g. 4 8 16) on the finalists' "
                 "episodes, into results.json's judged_archs")
      ->group("Evaluation");
  app.add_option("--export-arch", options.export_arch,
                 "with --resume: write the checkpoint's GHN estimate of this architecture (e.g. "
                 "4 or 16-8) as policy.h, policy_int8.h and policy.ckpt in --out, nothing else")
      ->group("Export");
  app.add_option("--keep-checkpoints", options.keep_checkpoints,
                 "env steps (e.g. 12000000 50000000) at which the training also keeps "
                 "checkpoint_<steps>.ckpt in --out")
      ->group("Run");
  // Every PpoConfig field (--seed, --envs, --lr, --meta-batch, --kl-adaptive, ...); the search
  // writes its CSV log and checkpoint into --out.
  nasrl_examples::add_ppo_config_options(app, config);
  app.add_option("--seeds", options.seeds,
                 "seeds --seed, --seed + 1, ...: one folder each and a table over them")
      ->capture_default_str()
      ->group("Run");
  nasrl_examples::add_search_options(app, options);
  app.add_option("--hover-distance", options.hover_distance,
                 "export rule: mean distance to the goal over the last 5 s, at most [m]")
      ->capture_default_str()
      ->group("Export");
  app.add_option("--max-crash-rate", options.max_crash_rate,
                 "export rule: share of crashed episodes, at most")
      ->capture_default_str()
      ->group("Export");
  nasrl_examples::add_finetune_options(app, options, "Export");
  app.add_option("--finetune-archs", options.finetune_archs,
                 "fine-tune these architectures (e.g. 8 16-8) instead, in this order")
      ->group("Export");
  app.add_option("--finetune-log-std", options.finetune_log_std,
                 "fine-tuning's exploration starts at the config's initial log-std (initial) or "
                 "at the one the search learned (search)")
      ->capture_default_str()
      ->group("Export");
  app.add_option("--train-episode-seconds", options.train_episode_seconds,
                 "length of training episodes (evaluation episodes stay 15 s)")
      ->capture_default_str()
      ->group("Quadrotor");
  app.add_flag("--randomize", options.randomize,
               "train on a new randomised airframe per episode (mass, inertia, thrust, motors, "
               "gyro bias, action latency) with QuadSwarm's sensor noise")
      ->group("Robustness");
  app.add_option("--airframes", options.airframes,
                 "judge the picks on this many randomised airframes (0: none)")
      ->capture_default_str()
      ->group("Robustness");
  app.add_option("--airframe-episodes", options.airframe_episodes,
                 "episodes on each randomised airframe")
      ->capture_default_str()
      ->group("Robustness");
  app.add_flag("--goal-shift,!--no-goal-shift", options.goal_shift,
               "judge every policy with the error integral shifting the goal it sees "
               "(QuadrotorWithGoalShift), as a firmware must add it; training is unchanged")
      ->capture_default_str()
      ->group("Evaluation");
  app.add_option("--robust-distance", options.robust_distance,
                 "export rule: hover error on the worst airframe, at most [m] (0: not required)")
      ->capture_default_str()
      ->group("Robustness");
  app.add_flag("--baseline", options.baseline,
               "Table I: the exported architecture also by PPO from scratch (fine-tuning steps, "
               "and search + fine-tuning steps)")
      ->group("Evaluation");
  app.add_option("--baseline-hidden", options.baseline_hidden,
                 "also PPO from scratch on these hidden widths (search + fine-tuning steps)")
      ->group("Evaluation");
  CLI11_PARSE(app, argc, argv);

  try {
    validate(options);
    const fs::path out = options.out;
    if (options.seeds == 1) {
      run_search(options, config, out, comm);
      return 0;
    }
    std::vector<nlohmann::json> results;
    for (int k = 0; k < options.seeds; ++k) {
      rl::PpoConfig seed_config = config;
      seed_config.seed = config.seed + static_cast<std::uint64_t>(k);
      const fs::path folder = out / ("seed_" + std::to_string(seed_config.seed));
      if (auto done = finished_results(folder)) {
        if (comm.is_root()) std::cerr << folder << " is complete, not run again\n";
        results.push_back(std::move(*done));
        continue;
      }
      Options seed_options = options;
      if (fs::exists(folder / "checkpoint.ckpt"))
        seed_options.resume = (folder / "checkpoint.ckpt").string();
      results.push_back(run_search(seed_options, seed_config, folder, comm));
    }
    if (comm.is_root()) write_seed_table(results, options, out);
  } catch (const nasrl_examples::StoppedBySignal& stopped) {
    std::cout << stopped.message << std::endl;
    return 0;
  } catch (const std::exception& error) {
    if (comm.size() > 1) comm.abort(error.what());
    std::cerr << "hyperppo_quadrotor: " << error.what() << "\n";
    return 1;
  }
  return 0;
}
