#pragma once
// The RL-DARTS study's training (darts_study.hpp): its options, one phase of PPO on a Task's
// environment — resumed from its checkpoint, timed in wall-clock and CPU seconds over every
// sitting (<phase>_time.csv), judged on the task's evaluation episodes — and random cells.

#include <CLI/CLI.hpp>

#include <chrono>
#include <cmath>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "darts_summary.hpp"
#include "nasrl/core/csv_rows.hpp"
#include "nasrl/eval/evaluate.hpp"
#include "nasrl/nn/darts/policy.hpp"
#include "nasrl/nn/darts/random_search.hpp"
#include "nasrl/rl/ppo.hpp"
#include "output_files.hpp"
#include "stop_on_signal.hpp"

namespace nasrl_examples::darts_study {

namespace fs = std::filesystem;
namespace darts = nasrl::nn::darts;
using nasrl::Index;

inline constexpr int cell_nodes = 4;  // I, intermediate nodes per cell (docs/design.md §7)
using CellPolicy = darts::DiscretePolicy<float, OpSet>;

struct Options {
  std::vector<std::uint64_t> seeds{1, 2, 3};
  std::vector<std::string> methods{"darts", "random", "mlp"};
  long search_steps = 2'000'000;
  long retrain_steps = 2'000'000;
  long candidate_steps = 200'000;  // per random-search candidate
  std::string random_budget = "steps";
  int spread_cells = 8;
  // The cells of the spread study are drawn from this seed, not the run's, so that every run seed
  // trains the same architectures and their seed-to-seed spread can be told from the cells'.
  std::uint64_t spread_draw_seed = 0;
  double alpha_learning_rate = 0;  // 0: the PPO learning rate
  Index width = 16;
  Index num_cells = 1;
  Index num_inputs = 1;
  Index keep = 2;
  double temperature = 1.0;
  int eval_episodes = 10;
  std::string out;
  bool summarize = false;
};

template <class Env>
darts::SupernetConfig supernet_config(const Options& options) {
  return {.input_size = Env::obs_dim,
          .num_cells = options.num_cells,
          .cell = {.width = options.width,
                   .num_inputs = options.num_inputs,
                   .temperature = options.temperature}};
}

// Wall-clock and process CPU seconds since construction, plus those of earlier sittings.
class PhaseClock {
 public:
  PhaseClock(double earlier_wall = 0, double earlier_cpu = 0)
      : earlier_wall_(earlier_wall), earlier_cpu_(earlier_cpu) {}
  [[nodiscard]] double wall() const {
    return earlier_wall_ +
           std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start_).count();
  }
  [[nodiscard]] double cpu() const {
    return earlier_cpu_ + static_cast<double>(std::clock() - cpu_start_) / CLOCKS_PER_SEC;
  }

 private:
  double earlier_wall_, earlier_cpu_;
  std::chrono::steady_clock::time_point wall_start_ = std::chrono::steady_clock::now();
  std::clock_t cpu_start_ = std::clock();
};

// What a phase of training needs beside its policy: where it logs, how it stops.
struct Phase {
  fs::path csv;              // the trainer's log; checkpoint and time log sit beside it
  bool checkpointed = true;  // false: short runs (random-search candidates) start over
  const StopOnSignal& stop;
};

inline fs::path checkpoint_of(const fs::path& csv) {
  return fs::path(csv).replace_extension(".ckpt");
}
inline fs::path time_log_of(const fs::path& csv) {
  return fs::path(csv).replace_extension("").concat("_time.csv");
}

// The time log's last row up to `iteration` (earlier sittings' seconds), cutting later rows.
inline PhaseClock resume_clock(const fs::path& time_log, long iteration) {
  nasrl::core::keep_csv_rows_up_to(time_log, iteration);
  std::ifstream rows(time_log);
  std::string line, last;
  for (bool header = true; std::getline(rows, line); header = false)
    if (!header && !line.empty()) last = line;
  if (last.empty()) return {};
  std::vector<std::string> cells;
  std::stringstream row(last);
  for (std::string cell; std::getline(row, cell, ',');) cells.push_back(cell);
  double seconds[2] = {0, 0};
  bool valid = cells.size() == 3;
  for (std::size_t i = 0; valid && i < 2; ++i)
    valid = nasrl::core::parse_csv_cell(cells[i + 1], seconds[i]);
  nasrl::core::require(valid, "'", time_log.string(), "' ends with the row '", last,
                       "', expected iteration,seconds,cpu_seconds");
  return {seconds[0], seconds[1]};
}

// PPO with `policy` from scratch (environments seeded from config.seed), resumed from the
// phase's checkpoint when an earlier sitting left one; on_resume(trainer) sees the trainer after
// that load, on_iteration(trainer, stats) after each iteration. The trained policy is judged on
// `eval_episodes` deterministic episodes from the same start states for every method and seed.
template <class Task, class Policy, class OnIteration, class OnResume>
Outcome train(const Task& task, Policy& policy, const std::string& name,
              nasrl::rl::PpoConfig config, long steps, const Phase& phase, int eval_episodes,
              std::uint64_t trainer_seed, OnIteration&& on_iteration, OnResume&& on_resume) {
  using Env = typename Task::Env;
  config.csv_log = phase.csv.string();
  config.checkpoint = phase.checkpointed ? checkpoint_of(phase.csv).string() : std::string();
  nasrl::env::VecEnv<Env> envs(config.num_envs, config.seed, config.env_threads, task.train_env);
  nasrl::rl::Ppo<Env, float, Policy> trainer(config, std::move(policy), envs,
                                             nasrl::core::Rng(trainer_seed), name);
  const fs::path time_log = time_log_of(phase.csv);
  PhaseClock clock;
  const bool resumed = !config.checkpoint.empty() && fs::exists(config.checkpoint);
  if (resumed) {
    trainer.load_checkpoint(config.checkpoint);  // also cuts phase.csv back to the checkpoint
    clock = resume_clock(time_log, trainer.iteration());
    on_resume(trainer);
    std::cerr << task.program << ": " << name << " resumed from " << config.checkpoint << " at "
              << trainer.env_steps() << " env steps\n";
  }
  if (phase.checkpointed && (!resumed || !fs::exists(time_log)))  // a new run, or an older study's
    write_text(time_log, "iteration,wall_seconds,cpu_seconds\n");
  std::ofstream times;
  if (phase.checkpointed) times.open(time_log, std::ios::app);
  trainer.train(steps, [&](const nasrl::rl::IterationStats& stats) {
    on_iteration(trainer, stats);
    if (phase.checkpointed)
      times << stats.iteration << ',' << clock.wall() << ',' << clock.cpu()
            << std::endl;  // before the iteration's checkpoint
    phase.stop.poll(trainer);
  });
  if (!phase.checkpointed && nasrl::core::StopSignals::stop_requested())
    throw StoppedBySignal{std::string(task.program) + ": stopped by signal " +
                          std::to_string(nasrl::core::StopSignals::received_signal()) +
                          " during a " + name +
                          " (run the same command to continue; this run starts over)"};
  phase.stop.finish(trainer, task.program, "run the same command to continue");
  Outcome outcome;
  outcome.seconds = clock.wall();
  outcome.cpu_seconds = clock.cpu();
  outcome.train_return = trainer.last_stats().mean_episode_return;
  outcome.env_steps = trainer.env_steps();
  policy = trainer.actor().policy(0);
  outcome.params = nasrl::core::num_params(policy);
  nasrl::env::VecEnv<Env> eval_envs(eval_episodes, 1, config.env_threads, task.eval_env);
  nasrl::eval::EvalOptions options;
  options.episodes = eval_episodes;
  options.seed = 900'000;  // the same start states for every method and seed
  const auto row =
      nasrl::eval::evaluate_policy(policy, eval_envs, trainer.obs_norm(), options, Task::metrics);
  outcome.eval_return = row.mean_return;
  outcome.eval_std = row.std_return;
  outcome.metrics = row.metrics;
  return outcome;
}

inline auto no_callback = [](auto&, const nasrl::rl::IterationStats&) {};
inline auto no_resume = [](auto&) {};

// A random cell of the study's shape: its edges, then (from the same or another draw) its weights.
template <class Env>
darts::NetworkEdges random_edges(const Options& options, nasrl::core::Rng& draw) {
  return darts::random_network_edges<OpSet>(supernet_config<Env>(options), cell_nodes, options.keep,
                                            draw);
}

template <class Env>
CellPolicy cell_policy(const Options& options, const darts::NetworkEdges& edges,
                       nasrl::core::Rng& init) {
  return darts::discrete_policy<float, OpSet>(supernet_config<Env>(options), edges, Env::act_dim,
                                              init);
}

}  // namespace nasrl_examples::darts_study
