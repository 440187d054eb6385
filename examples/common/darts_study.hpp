#pragma once
// The RL-DARTS study (seed 001 §3, docs/darts.md) on any environment, written once for
// darts_walker, darts_quadrotor and darts_pendulum. A Task names the environment and how it is
// judged:
//   using Env;  static constexpr const char* program;  typename Env::Config train_env, eval_env;
//   void study_defaults(Options&) const;  rl::PpoConfig ppo_defaults() const;
//   void add_options(CLI::App&);  void finish_options();  (after parsing: derive eval_env)
//   static std::map<std::string, double> metrics(const std::vector<typename Env::Info>&);
//   nlohmann::json env_json() const;
// Methods of one seed: darts (supernet search, δ(α), retraining), random (random cells, the best
// retrained; budget = the search's env steps, or its wall-clock), mlp (the fixed MLP), cells (the
// same --spread-cells random cells for every seed, each trained like a retraining: how much
// architecture matters on the task). Every training phase checkpoints beside its CSV and resumes
// bitwise; wall-clock and CPU seconds of earlier sittings are kept in <phase>_time.csv.

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "darts_methods.hpp"
#include "help_format.hpp"
#include "nasrl/rl/config_json.hpp"
#include "ppo_cli.hpp"
#include "stop_on_signal.hpp"

namespace nasrl_examples::darts_study {

// Whether `method` of the seed folder `dir` has finished: its results are written last.
inline bool finished(const std::string& method, const fs::path& dir, const Options& options) {
  const fs::path json = dir / (method + ".json");
  if (!fs::exists(json)) return false;
  if (method == "darts") return read_json(json).contains("retrain");
  if (method == "cells")
    return read_cells_record(json, options)["cells"].get<int>() >= options.spread_cells;
  return true;
}

// The program: flags, then every method of every seed (finished ones skipped), then the summary.
template <class Task>
int run_study(int argc, char** argv, Task task, const std::string& description) {
  nasrl::rl::PpoConfig config = task.ppo_defaults();
  Options options;
  options.out = std::string("out/") + task.program;
  task.study_defaults(options);
  CLI::App app{description};
  use_help_format(app);
  app.add_option("--seeds", options.seeds, "run seeds (override --seed)")
      ->capture_default_str()
      ->group("Run");
  app.add_option("--methods", options.methods,
                 "darts, random (after darts with --random-budget seconds), mlp, cells")
      ->capture_default_str()
      ->group("Run");
  app.add_option("--search-steps", options.search_steps, "supernet training env steps")
      ->capture_default_str()
      ->group("Search");
  app.add_option("--retrain-steps", options.retrain_steps,
                 "env steps of every retraining, of the MLP and of each spread cell")
      ->capture_default_str()
      ->group("Search");
  app.add_option("--candidate-steps", options.candidate_steps,
                 "env steps per random-search candidate")
      ->capture_default_str()
      ->group("Search");
  app.add_option("--random-budget", options.random_budget,
                 "random search's budget: steps (the supernet search's env steps) or seconds "
                 "(its wall-clock)")
      ->capture_default_str()
      ->check(CLI::IsMember({"steps", "seconds"}))
      ->group("Search");
  app.add_option("--spread-cells", options.spread_cells,
                 "cells: random cells trained per seed (the same cells for every seed)")
      ->capture_default_str()
      ->check(CLI::Range(2, 1000))
      ->group("Search");
  app.add_option("--spread-draw-seed", options.spread_draw_seed,
                 "cells: the seed the random cells are drawn from (not the run seed)")
      ->capture_default_str()
      ->group("Search");
  app.add_option("--alpha-lr", options.alpha_learning_rate,
                 "initial learning rate of α (follows the schedule with θ's); 0: --lr")
      ->capture_default_str()
      ->group("DARTS");
  app.add_option("--width", options.width, "features per cell state")
      ->capture_default_str()
      ->group("DARTS");
  app.add_option("--cells", options.num_cells, "stacked cells")
      ->capture_default_str()
      ->group("DARTS");
  app.add_option("--cell-inputs", options.num_inputs, "inputs per cell (1 or 2)")
      ->capture_default_str()
      ->group("DARTS");
  app.add_option("--keep", options.keep, "K, edges kept per node by δ(α)")
      ->capture_default_str()
      ->group("DARTS");
  app.add_option("--temperature", options.temperature, "softmax temperature of α")
      ->capture_default_str()
      ->group("DARTS");
  app.add_option("--eval-episodes", options.eval_episodes, "deterministic evaluation episodes")
      ->capture_default_str()
      ->group("Evaluation");
  app.add_option("--out", options.out, "output folder")->capture_default_str()->group("Run");
  app.add_flag("--summarize", options.summarize,
               "only write tables, plots and cell.dot from the seed folders in --out")
      ->group("Run");
  task.add_options(app);
  add_ppo_config_options(app, config);
  CLI11_PARSE(app, argc, argv);

  try {
    task.finish_options();
    for (const auto& method : options.methods)
      nasrl::core::require(
          method == "darts" || method == "random" || method == "mlp" || method == "cells",
          "--methods: '", method, "' is unknown, expected darts, random, mlp or cells");
    const bool random = std::find(options.methods.begin(), options.methods.end(), "random") !=
                        options.methods.end();
    nasrl::core::require(!random || options.summarize || options.random_budget == "seconds" ||
                             options.candidate_steps <= options.search_steps,
                         "--candidate-steps ", options.candidate_steps,
                         " with --random-budget steps, expected <= --search-steps ",
                         options.search_steps);
    const StopOnSignal stop(true);
    const fs::path out = options.out;
    fs::create_directories(out);
    if (!options.summarize) {
      for (std::uint64_t seed : options.seeds) {
        const fs::path dir = out / ("seed_" + std::to_string(seed));
        fs::create_directories(dir);
        config.seed = seed;
        // Not rl::save_config: processes running other methods of this seed write it too.
        write_json(dir / "config.json", nasrl::rl::to_json(config));
        write_json(dir / "study.json", {{"task", task.env_json()},
                                        {"width", options.width},
                                        {"cells", options.num_cells},
                                        {"cell_inputs", options.num_inputs},
                                        {"keep", options.keep},
                                        {"temperature", options.temperature},
                                        {"search_steps", options.search_steps},
                                        {"retrain_steps", options.retrain_steps},
                                        {"candidate_steps", options.candidate_steps},
                                        {"random_budget", options.random_budget},
                                        {"spread_cells", options.spread_cells},
                                        {"spread_draw_seed", options.spread_draw_seed},
                                        {"eval_episodes", options.eval_episodes}});
        for (const auto& method : options.methods) {
          if (finished(method, dir, options)) {
            std::cerr << task.program << ": " << method << " of seed " << seed
                      << " is done, skipped\n";
            continue;
          }
          if (method == "darts") run_darts(task, options, config, seed, dir, stop);
          if (method == "random") run_random(task, options, config, seed, dir, stop);
          if (method == "mlp") run_mlp(task, options, config, seed, dir, stop);
          if (method == "cells") run_spread_cells(task, options, config, seed, dir, stop);
        }
      }
    }
    summarize(task.program, options.eval_episodes, out);
  } catch (const StoppedBySignal& stopped) {
    std::cerr << stopped.message << "\n";
    return 0;
  } catch (const std::exception& error) {
    std::cerr << task.program << ": " << error.what() << "\n";
    return 1;
  }
  return 0;
}

}  // namespace nasrl_examples::darts_study
