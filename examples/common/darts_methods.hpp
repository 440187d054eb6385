#pragma once
// The RL-DARTS study's methods for one seed (darts_study.hpp): darts (supernet search with α
// logged, δ(α), retraining), random (random cells within the search's env steps or wall-clock,
// the best retrained), cells (the spread study's fixed random cells), mlp (the fixed MLP).

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "darts_summary.hpp"
#include "darts_training.hpp"
#include "nasrl/core/csv_rows.hpp"
#include "nasrl/nn/darts/arch_log.hpp"
#include "nasrl/nn/dynamic_mlp.hpp"

namespace nasrl_examples::darts_study {

using MlpPolicy = nasrl::nn::DynamicMlp<float, nasrl::nn::Relu>;

// (1)-(3): supernet search with α logged every iteration, δ(α), retraining of the cell.
template <class Task>
void run_darts(const Task& task, const Options& options, const nasrl::rl::PpoConfig& config,
               std::uint64_t seed, const fs::path& dir, const StopOnSignal& stop) {
  using Env = typename Task::Env;
  nasrl::core::Rng rng(seed);
  nasrl::core::Rng init = rng.split(1);
  auto supernet = darts::make_supernet_policy<float, cell_nodes, OpSet>(
      supernet_config<Env>(options), Env::act_dim, init);
  const double alpha_lr =
      options.alpha_learning_rate > 0 ? options.alpha_learning_rate : config.learning_rate;
  darts::set_arch_learning_rate_scale(supernet, alpha_lr / config.learning_rate);
  const fs::path search_csv = dir / "darts_search_train.csv";
  std::optional<darts::ArchWeightLog> alpha_log;
  if (!fs::exists(checkpoint_of(search_csv))) {  // else continued from the checkpoint's iteration
    alpha_log.emplace(dir / "alpha_weights.csv");
    alpha_log->write(0, 0, supernet);
  }
  std::cerr << "[seed " << seed << "] darts: supernet search, " << options.search_steps
            << " steps\n";
  const Outcome search = train(
      task, supernet, "supernet", config, options.search_steps, {search_csv, true, stop},
      options.eval_episodes, seed + 100,
      [&](auto& trainer, const nasrl::rl::IterationStats& stats) {
        alpha_log->write(stats.iteration, stats.env_steps, trainer.actor().policy(0));
      },
      [&](auto& trainer) { alpha_log.emplace(dir / "alpha_weights.csv", trainer.iteration()); });
  // Written now: a wall-clock random search of this seed (its budget) can start in parallel.
  write_json(dir / "darts.json", {{"search", to_json("darts supernet", search, "supernet")}});
  nasrl::core::Rng discretize_rng = rng.split(2);
  CellPolicy cell = darts::discretize(supernet, options.keep, discretize_rng);
  write_text(dir / "cell.txt", cell.torso().to_string());
  write_text(dir / "cell.dot", cell.torso().to_dot("darts_cell"));
  std::cerr << "[seed " << seed << "] darts: discrete cell\n" << cell.torso().to_string();
  const Outcome retrain = train(task, cell, "darts cell", config, options.retrain_steps,
                                {dir / "darts_retrain_train.csv", true, stop},
                                options.eval_episodes, seed + 200, no_callback, no_resume);
  std::string arch = cell.torso().to_string();
  std::replace(arch.begin(), arch.end(), '\n', ';');
  write_json(dir / "darts.json", {{"search", to_json("darts supernet", search, "supernet")},
                                  {"retrain", to_json("darts cell", retrain, arch)}});
}

// The random search of an earlier sitting: its finished candidates (and their CSV rows), the best
// of them (the first of equal training returns), and the search's env steps, wall-clock and CPU
// seconds so far.
struct RandomSearchSoFar {
  int count = 0;
  int best_index = -1;
  double best_return = -INFINITY;
  long env_steps = 0;
  double seconds = 0, cpu_seconds = 0;
  std::string rows;
};

inline const std::string candidates_header =
    "candidate,params,train_return,env_steps,seconds,cpu_seconds,elapsed_seconds,"
    "elapsed_cpu_seconds,cell";

inline RandomSearchSoFar read_candidates(const fs::path& csv) {
  RandomSearchSoFar so_far;
  std::ifstream in(csv);
  std::string line;
  for (bool header = true; std::getline(in, line); header = false) {
    if (header) {
      if (line != candidates_header) return so_far;  // an older layout: the search starts over
      continue;
    }
    std::vector<std::string> fields;
    std::stringstream row(line);
    for (std::string field; fields.size() < 8 && std::getline(row, field, ',');)
      fields.push_back(field);
    const auto field = [&]<class T>(std::size_t i, T value) {
      nasrl::core::require(nasrl::core::parse_csv_cell(fields[i], value), "'", csv.string(),
                           "' row ", so_far.count + 1, " field ", i + 1, " is '", fields[i],
                           "', expected a number");
      return value;
    };
    nasrl::core::require(fields.size() == 8 && field(0, 0) == so_far.count, "'", csv.string(),
                         "' row ", so_far.count + 1, " is '", line, "', expected candidate ",
                         so_far.count);
    const double train_return = field(2, 0.0);
    if (so_far.best_index < 0 || train_return > so_far.best_return) {
      so_far.best_index = so_far.count;
      so_far.best_return = train_return;
    }
    so_far.env_steps += field(3, 0L);
    so_far.seconds = field(6, 0.0);
    so_far.cpu_seconds = field(7, 0.0);
    so_far.rows += line + "\n";
    ++so_far.count;
  }
  return so_far;
}

// (b): random discrete cells, each trained candidate_steps, within the supernet search's env
// steps (--random-budget steps: floor(search / candidate steps) candidates) or its wall-clock
// (seconds: after darts); the best by training return is retrained from scratch like δ(α)'s cell.
template <class Task>
void run_random(const Task& task, const Options& options, const nasrl::rl::PpoConfig& config,
                std::uint64_t seed, const fs::path& dir, const StopOnSignal& stop) {
  using Env = typename Task::Env;
  const bool by_steps = options.random_budget == "steps";
  const long planned = options.search_steps / options.candidate_steps;
  double budget_seconds = 0;
  if (!by_steps) {
    const fs::path darts_json = dir / "darts.json";
    nasrl::core::require(fs::exists(darts_json), "random search of seed ", seed, " needs '",
                         darts_json.string(),
                         "' (its budget is the supernet's wall-clock): run --methods darts first");
    budget_seconds = read_json(darts_json)["search"]["seconds"].get<double>();
  }
  const nasrl::core::Rng rng = nasrl::core::Rng(seed).split(3);
  const fs::path candidates_csv = dir / "random_candidates.csv";
  RandomSearchSoFar so_far = read_candidates(candidates_csv);
  int count = so_far.count;
  int best_index = so_far.best_index;
  double best_return = so_far.best_return;
  long env_steps = so_far.env_steps;
  if (count > 0)
    std::cerr << "[seed " << seed << "] random: continuing after " << count << " candidates\n";
  const PhaseClock clock(so_far.seconds, so_far.cpu_seconds);
  for (;;) {
    if (by_steps ? count >= planned
                 : count > 0 && clock.wall() + clock.wall() / count > budget_seconds)
      break;  // in seconds: start a candidate only if it is expected to end within the budget
    nasrl::core::Rng draw = rng.split(std::uint64_t(count));
    const darts::NetworkEdges edges = random_edges<Env>(options, draw);
    CellPolicy policy = cell_policy<Env>(options, edges, draw);
    const Outcome outcome = train(task, policy, "random cell", config, options.candidate_steps,
                                  {dir / "random_candidate_train.csv", false, stop}, 1,
                                  seed + 300 + count, no_callback, no_resume);
    env_steps += outcome.env_steps;
    std::ostringstream row;
    // Every digit: a resumed search compares these returns, as read back, with new ones.
    row.precision(std::numeric_limits<double>::max_digits10);
    row << count << ',' << outcome.params << ',' << outcome.train_return << ',' << outcome.env_steps
        << ',' << outcome.seconds << ',' << outcome.cpu_seconds << ',' << clock.wall() << ','
        << clock.cpu() << ",\"" << edges_text(edges, options.num_inputs) << "\"\n";
    so_far.rows += row.str();
    // Replaced whole: what counts as finished is never a torn row.
    write_text(candidates_csv, candidates_header + "\n" + so_far.rows);
    std::cerr << "[seed " << seed << "] random: candidate " << count << " training return "
              << outcome.train_return << "\n";
    if (best_index < 0 || outcome.train_return > best_return) {
      best_index = count;
      best_return = outcome.train_return;
    }
    ++count;
  }
  const nlohmann::json search{
      {"seconds", clock.wall()}, {"cpu_seconds", clock.cpu()}, {"env_steps", env_steps}};
  nasrl::core::Rng best_draw = rng.split(std::uint64_t(best_index));
  const darts::NetworkEdges best = random_edges<Env>(options, best_draw);
  nasrl::core::Rng retrain_rng = rng.split(1'000'000);
  CellPolicy cell = cell_policy<Env>(options, best, retrain_rng);
  write_text(dir / "random_cell.txt", cell.torso().to_string());
  std::cerr << "[seed " << seed << "] random: retraining the best of " << count << " candidates, "
            << options.retrain_steps << " steps\n";
  const Outcome retrain = train(task, cell, "random cell", config, options.retrain_steps,
                                {dir / "random_retrain_train.csv", true, stop},
                                options.eval_episodes, seed + 200, no_callback, no_resume);
  write_json(
      dir / "random.json",
      {{"retrain", to_json("random search cell", retrain, edges_text(best, options.num_inputs))},
       {"search", search},
       {"candidates", count},
       {"candidate_steps", options.candidate_steps},
       {"budget", options.random_budget},
       {"budget_seconds", budget_seconds}});
}

// A spread cell's (or cells.json's) record, checked to be of this run's --spread-draw-seed: a
// study folder holds one draw of cells (records from before the flag are of draw 0).
inline nlohmann::json read_cells_record(const fs::path& json, const Options& options) {
  nlohmann::json record = read_json(json);
  const auto drawn = record.value("draw_seed", std::uint64_t{0});
  nasrl::core::require(drawn == options.spread_draw_seed, json.string(),
                       ": cells drawn with --spread-draw-seed ", drawn, ", expected ",
                       options.spread_draw_seed, " (use another --out)");
  return record;
}

// (c): how much architecture matters on the task: --spread-cells random cells, the same for
// every seed (drawn from --spread-draw-seed), each trained --retrain-steps from weights and
// environments of the run seed; cells/cell_<i>.json per cell, cells.json when all are done.
template <class Task>
void run_spread_cells(const Task& task, const Options& options, const nasrl::rl::PpoConfig& config,
                      std::uint64_t seed, const fs::path& dir, const StopOnSignal& stop) {
  using Env = typename Task::Env;
  const fs::path cells = dir / "cells";
  fs::create_directories(cells);
  const nasrl::core::Rng draws(options.spread_draw_seed);
  const nasrl::core::Rng weights = nasrl::core::Rng(seed).split(5);
  for (int index = 0; index < options.spread_cells; ++index) {
    const std::string name = "cell_" + std::to_string(index);
    if (fs::exists(cells / (name + ".json"))) {  // done, if with the same draw of cells
      read_cells_record(cells / (name + ".json"), options);
      continue;
    }
    nasrl::core::Rng draw = draws.split(std::uint64_t(index));
    const darts::NetworkEdges edges = random_edges<Env>(options, draw);
    nasrl::core::Rng init = weights.split(std::uint64_t(index));
    CellPolicy cell = cell_policy<Env>(options, edges, init);
    std::cerr << "[seed " << seed << "] cells: " << name << " of " << options.spread_cells << ", "
              << edges_text(edges, options.num_inputs) << "\n";
    const Outcome outcome =
        train(task, cell, "spread cell", config, options.retrain_steps,
              {cells / (name + "_train.csv"), true, stop}, options.eval_episodes,
              seed + 400 + index, no_callback, no_resume);
    write_json(
        cells / (name + ".json"),
        {{"index", index},
         {"draw_seed", options.spread_draw_seed},
         {"retrain", to_json("spread " + name, outcome, edges_text(edges, options.num_inputs))}});
  }
  write_json(dir / "cells.json",
             {{"cells", options.spread_cells}, {"draw_seed", options.spread_draw_seed}});
}
template <class Task>
void run_mlp(const Task& task, const Options& options, const nasrl::rl::PpoConfig& config,
             std::uint64_t seed, const fs::path& dir, const StopOnSignal& stop) {
  using Env = typename Task::Env;
  nasrl::core::Rng init = nasrl::core::Rng(seed).split(4);
  const std::vector<Index> hidden(config.policy_hidden.begin(), config.policy_hidden.end());
  MlpPolicy mlp(Env::obs_dim, hidden, Env::act_dim);
  mlp.init_orthogonal(init, std::sqrt(2.0), 0.01);
  std::string arch;
  for (Index w : hidden) arch += (arch.empty() ? "" : "-") + std::to_string(w);
  std::cerr << "[seed " << seed << "] mlp " << arch << ", " << options.retrain_steps << " steps\n";
  const Outcome outcome =
      train(task, mlp, "mlp", config, options.retrain_steps, {dir / "mlp_train.csv", true, stop},
            options.eval_episodes, seed + 200, no_callback, no_resume);
  write_json(dir / "mlp.json", {{"retrain", to_json("mlp " + arch, outcome, arch)}});
}

}  // namespace nasrl_examples::darts_study
