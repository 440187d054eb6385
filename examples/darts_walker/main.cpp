// darts_walker — RL-DARTS on the Bullet walker (seed 001 §3, docs/design.md §7): (1) a supernet
// policy (α and θ trained jointly by PPO), (2) discretisation δ(α) into a small cell, (3)
// retraining that cell from scratch; against (a) the fixed 64-64 MLP and (b) random search over
// discrete cells given the supernet's wall-clock, its best cell retrained like DARTS' cell.
//   darts_walker --seeds 1 2 3 --out out/darts_walker   (the study of docs/darts.md)
//   darts_walker --seeds 1 --search-steps 300000 --retrain-steps 300000 --candidate-steps 75000
// The methods of one seed can run in separate processes (--methods), random after darts, since
// its budget is the supernet's measured wall-clock (seed_<s>/darts.json, written as soon as the
// search ends); --summarize then reads every seed folder and writes table.md, table.csv,
// learning_curves.png, alpha_weights.png (first seed) and cell.dot (first seed). Per seed:
// <method>_train.csv (trainer log), alpha_weights.csv, cell.txt/cell.dot, random_candidates.csv,
// <method>.json. A method whose results are written (<method>.json; darts: with its retraining)
// is skipped. Every training phase (supernet search, each retraining, the MLP) checkpoints
// beside its CSV (<phase>_train.ckpt, every --checkpoint-every iterations and on Ctrl-C /
// SIGTERM, which stop the study after the current iteration); the same command resumes the
// phase from there, bitwise as if it had not stopped, and the random search from its last
// finished candidate (random_candidates.csv), so a study longer than one sitting continues.

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "../common/output_files.hpp"
#include "../common/ppo_cli.hpp"
#include "../common/stop_on_signal.hpp"
#include "nasrl/env/bullet/walker.hpp"
#include "nasrl/nn/darts/arch_log.hpp"
#include "nasrl/nn/darts/policy.hpp"
#include "nasrl/nn/darts/random_search.hpp"
#include "nasrl/nn/dynamic_mlp.hpp"
#include "nasrl/rl/config_json.hpp"
#include "nasrl/rl/ppo.hpp"

namespace fs = std::filesystem;
using namespace nasrl;
using Walker = env::bullet::Walker;
namespace darts = nasrl::nn::darts;

namespace {

constexpr int cell_nodes = 4;  // I, intermediate nodes per cell (docs/design.md §7 default)
using OpSet = darts::DefaultOpSet;
using SupernetPolicy = darts::SupernetPolicy<float, cell_nodes, OpSet>;
using CellPolicy = darts::DiscretePolicy<float, OpSet>;
using MlpPolicy = nn::DynamicMlp<float, nn::Relu>;

struct Options {
  std::vector<std::uint64_t> seeds{1, 2, 3};
  std::vector<std::string> methods{"darts", "random", "mlp"};
  // The study of docs/darts.md (25-45 min per seed on the shared 2-core machine).
  long search_steps = 2'000'000;
  long retrain_steps = 2'000'000;
  long candidate_steps = 200'000;  // per random-search candidate
  double alpha_learning_rate = 0;  // 0: the PPO learning rate
  Index width = 16;
  Index num_cells = 1;
  Index num_inputs = 1;
  Index keep = 2;
  double temperature = 1.0;
  int eval_episodes = 10;
  std::string out = "out/darts_walker";
  bool summarize = false;
};

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

darts::SupernetConfig supernet_config(const Options& options) {
  return {.input_size = Walker::obs_dim,
          .num_cells = options.num_cells,
          .cell = {.width = options.width,
                   .num_inputs = options.num_inputs,
                   .temperature = options.temperature}};
}

// Deterministic (mean-action) return over `episodes` episodes from fixed start seeds, the same
// for every method.
template <class Policy>
std::pair<double, double> evaluate(Policy& policy, const rl::RunningNorm<Walker::obs_dim>& norm,
                                   bool normalize, int episodes) {
  Walker walker;
  Batch<float, Walker::obs_dim> x(Walker::obs_dim, 1);
  std::vector<double> returns;
  for (int e = 0; e < episodes; ++e) {
    auto obs = walker.reset(900'000 + static_cast<std::uint64_t>(e));
    double total = 0;
    for (;;) {
      if (normalize)
        norm.normalize(obs, x);
      else
        x = obs.cast<float>();
      const auto& mean = policy.forward(x);
      const auto step = walker.step(mean.col(0).template cast<double>());
      total += step.reward;
      obs = step.observation;
      if (step.terminated || step.truncated) break;
    }
    returns.push_back(total);
  }
  double mean = 0, square = 0;
  for (double r : returns) mean += r / episodes;
  for (double r : returns) square += (r - mean) * (r - mean) / episodes;
  return {mean, std::sqrt(square)};
}

struct Outcome {
  double seconds = 0;
  double train_return = NAN;  // mean of the last 100 training episodes
  double eval_return = NAN;
  double eval_std = NAN;
  long env_steps = 0;
  Index params = 0;
};

// Training seconds of the iterations a CSV log holds: each row's samples over its rate.
double logged_training_seconds(const fs::path& csv, long samples_per_iteration) {
  std::ifstream in(csv);
  std::string line;
  double seconds = 0;
  for (bool header = true; std::getline(in, line); header = false) {
    if (header || line.empty()) continue;
    const std::size_t rate = line.find(',', line.find(',') + 1) + 1;
    seconds += static_cast<double>(samples_per_iteration) / std::stod(line.substr(rate));
  }
  return seconds;
}

// What a phase of training needs beside its policy: where it logs, how it stops.
struct Phase {
  fs::path csv;              // the trainer's log; the checkpoint sits beside it (.ckpt)
  bool checkpointed = true;  // false: short runs (random-search candidates) start over
  const nasrl_examples::StopOnSignal& stop;
};

fs::path checkpoint_of(const fs::path& csv) {
  return fs::path(csv).replace_extension(".ckpt");
}

// PPO on the walker with `policy` from scratch (environments seeded from config.seed), resumed
// from the phase's checkpoint when an earlier sitting left one; on_resume(trainer) sees the
// trainer after that load, on_iteration(trainer, stats) after each iteration. Returns the
// trained policy too; seconds include the earlier sittings' iterations (from the CSV log).
template <class Policy, class OnIteration, class OnResume>
Outcome train(Policy& policy, const std::string& name, rl::PpoConfig config, long steps,
              const Phase& phase, int eval_episodes, std::uint64_t trainer_seed,
              OnIteration&& on_iteration, OnResume&& on_resume) {
  config.csv_log = phase.csv.string();
  config.checkpoint = phase.checkpointed ? checkpoint_of(phase.csv).string() : std::string();
  env::VecEnv<Walker> envs(config.num_envs, config.seed, config.env_threads);
  rl::Ppo<Walker, float, Policy> trainer(config, std::move(policy), envs, core::Rng(trainer_seed),
                                         name);
  double earlier_seconds = 0;
  if (!config.checkpoint.empty() && fs::exists(config.checkpoint)) {
    trainer.load_checkpoint(config.checkpoint);
    nasrl_examples::keep_rows_up_to(phase.csv, trainer.iteration());
    earlier_seconds = logged_training_seconds(phase.csv, config.samples_per_iteration());
    on_resume(trainer);
    std::cerr << "darts_walker: " << name << " resumed from " << config.checkpoint << " at "
              << trainer.env_steps() << " env steps\n";
  }
  const auto start = std::chrono::steady_clock::now();
  trainer.train(steps, [&](const rl::IterationStats& stats) {
    on_iteration(trainer, stats);
    phase.stop.poll(trainer);
  });
  if (!phase.checkpointed && core::StopSignals::stop_requested())
    throw nasrl_examples::StoppedBySignal{"darts_walker: stopped by signal " +
                                          std::to_string(core::StopSignals::received_signal()) +
                                          " during a " + name +
                                          " (run the same command to continue; this run starts "
                                          "over)"};
  phase.stop.finish(trainer, "darts_walker", "run the same command to continue");
  Outcome outcome;
  outcome.seconds = earlier_seconds + seconds_since(start);
  outcome.train_return = trainer.last_stats().mean_episode_return;
  outcome.env_steps = trainer.env_steps();
  policy = trainer.actor().policy(0);
  outcome.params = core::num_params(policy);
  std::tie(outcome.eval_return, outcome.eval_std) =
      evaluate(policy, trainer.obs_norm(), config.normalize_observations, eval_episodes);
  return outcome;
}

auto no_callback = [](auto&, const rl::IterationStats&) {};
auto no_resume = [](auto&) {};

nlohmann::json to_json(const std::string& method, const Outcome& o, const std::string& arch) {
  return {{"method", method},
          {"params", o.params},
          {"seconds", o.seconds},
          {"env_steps", o.env_steps},
          {"train_return", o.train_return},
          {"eval_return", o.eval_return},
          {"eval_std", o.eval_std},
          {"arch", arch}};
}

void write_json(const fs::path& path, const nlohmann::json& json) {
  const fs::path temp = fs::path(path) += ".tmp";
  std::ofstream(temp) << json.dump(2) << "\n";
  fs::rename(temp, path);
}

// One line per network, e.g. "c0: node0 <- in0 (relu); node1 <- in0 (skip), node0 (tanh)".
std::string edges_text(const darts::NetworkEdges& cells, Index num_inputs) {
  auto state = [&](Index s) {
    return s < num_inputs ? "in" + std::to_string(s) : "node" + std::to_string(s - num_inputs);
  };
  std::ostringstream text;
  for (std::size_t k = 0; k < cells.size(); ++k) {
    text << (k ? " | " : "") << "c" << k << ":";
    for (std::size_t node = 0; node < cells[k].size(); ++node) {
      text << (node ? ";" : "") << " node" << node << " <-";
      for (std::size_t e = 0; e < cells[k][node].size(); ++e)
        text << (e ? ", " : " ") << state(cells[k][node][e].from) << " ("
             << OpSet::names[cells[k][node][e].op] << ")";
    }
  }
  return text.str();
}

// (1)-(3): supernet search with α logged every iteration, δ(α), retraining of the cell.
void run_darts(const Options& options, const rl::PpoConfig& config, std::uint64_t seed,
               const fs::path& dir, const nasrl_examples::StopOnSignal& stop) {
  core::Rng rng(seed);
  core::Rng init = rng.split(1);
  auto supernet = darts::make_supernet_policy<float, cell_nodes, OpSet>(supernet_config(options),
                                                                        Walker::act_dim, init);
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
      supernet, "supernet", config, options.search_steps, {search_csv, true, stop},
      options.eval_episodes, seed + 100,
      [&](auto& trainer, const rl::IterationStats& stats) {
        alpha_log->write(stats.iteration, stats.env_steps, trainer.actor().policy(0));
      },
      [&](auto& trainer) { alpha_log.emplace(dir / "alpha_weights.csv", trainer.iteration()); });
  // Written now so that the random search of this seed (its budget) can start in parallel.
  write_json(dir / "darts.json", {{"search", to_json("darts supernet", search, "supernet")}});
  core::Rng discretize_rng = rng.split(2);
  CellPolicy cell = darts::discretize(supernet, options.keep, discretize_rng);
  std::ofstream(dir / "cell.txt") << cell.torso().to_string();
  std::ofstream(dir / "cell.dot") << cell.torso().to_dot("darts_cell");
  std::cerr << "[seed " << seed << "] darts: discrete cell\n" << cell.torso().to_string();
  std::cerr << "[seed " << seed << "] darts: retraining the cell, " << options.retrain_steps
            << " steps\n";
  const Outcome retrain = train(cell, "darts cell", config, options.retrain_steps,
                                {dir / "darts_retrain_train.csv", true, stop},
                                options.eval_episodes, seed + 200, no_callback, no_resume);
  std::string arch = cell.torso().to_string();
  std::replace(arch.begin(), arch.end(), '\n', ';');
  write_json(dir / "darts.json", {{"search", to_json("darts supernet", search, "supernet")},
                                  {"retrain", to_json("darts cell", retrain, arch)}});
}

// The random search of an earlier sitting: its finished candidates, the best of them (the first
// of equal training returns) and the search's wall-clock when the last one ended.
struct RandomSearchSoFar {
  int count = 0;
  int best_index = -1;
  double best_return = -INFINITY;
  double elapsed = 0;
};

RandomSearchSoFar read_candidates(const fs::path& csv) {
  RandomSearchSoFar so_far;
  std::ifstream in(csv);
  std::string line;
  for (bool header = true; std::getline(in, line); header = false) {
    if (header) {
      if (line.find("elapsed_seconds") == std::string::npos) return so_far;  // an older layout
      continue;
    }
    std::vector<std::string> fields;
    std::stringstream row(line);
    for (std::string field; fields.size() < 5 && std::getline(row, field, ',');)
      fields.push_back(field);
    core::require(fields.size() == 5 && std::stoi(fields[0]) == so_far.count, "darts_walker: '",
                  csv.string(), "' row ", so_far.count + 1, " is '", line, "', expected candidate ",
                  so_far.count);
    const double train_return = std::stod(fields[2]);
    if (so_far.best_index < 0 || train_return > so_far.best_return) {
      so_far.best_index = so_far.count;
      so_far.best_return = train_return;
    }
    so_far.elapsed = std::stod(fields[4]);
    ++so_far.count;
  }
  return so_far;
}

// (b): random discrete cells, each trained candidate_steps, until the supernet's search
// wall-clock is spent; the best (by training return) is retrained from scratch.
void run_random(const Options& options, const rl::PpoConfig& config, std::uint64_t seed,
                const fs::path& dir, const nasrl_examples::StopOnSignal& stop) {
  const fs::path darts_json = dir / "darts.json";
  core::require(fs::exists(darts_json), "darts_walker: random search of seed ", seed, " needs '",
                darts_json.string(),
                "' (its budget is the supernet's wall-clock): run --methods darts first");
  const double budget =
      nlohmann::json::parse(std::ifstream(darts_json))["search"]["seconds"].get<double>();
  core::Rng rng = core::Rng(seed).split(3);
  // Candidate `index`'s cell: its draw decides the edges, then the initial weights.
  const auto draw_edges = [&](int index, core::Rng& draw) {
    draw = rng.split(std::uint64_t(index));
    return darts::random_network_edges<OpSet>(supernet_config(options), cell_nodes, options.keep,
                                              draw);
  };
  const fs::path candidates_csv = dir / "random_candidates.csv";
  const RandomSearchSoFar so_far = read_candidates(candidates_csv);
  int count = so_far.count;
  int best_index = so_far.best_index;
  double best_return = so_far.best_return;
  if (count > 0)
    std::cerr << "[seed " << seed << "] random: continuing after " << count << " candidates ("
              << so_far.elapsed << " of " << budget << " s)\n";
  std::ofstream candidates(candidates_csv, count > 0 ? std::ios::app : std::ios::trunc);
  if (count == 0) candidates << "candidate,params,train_return,seconds,elapsed_seconds,cell\n";
  const auto start = std::chrono::steady_clock::now();
  const auto elapsed = [&] { return so_far.elapsed + seconds_since(start); };
  for (;;) {
    // Start another candidate only if it is expected to end within the budget.
    if (count > 0 && elapsed() + elapsed() / count > budget) break;
    core::Rng draw(0);
    const auto edges = draw_edges(count, draw);
    auto policy = darts::discrete_policy<float, OpSet>(supernet_config(options), edges,
                                                       Walker::act_dim, draw);
    const Outcome outcome = train(policy, "random cell", config, options.candidate_steps,
                                  {dir / "random_candidate_train.csv", false, stop}, 1,
                                  seed + 300 + count, no_callback, no_resume);
    candidates << count << ',' << outcome.params << ',' << outcome.train_return << ','
               << outcome.seconds << ',' << elapsed() << ",\""
               << edges_text(edges, options.num_inputs) << "\"\n";
    candidates.flush();
    std::cerr << "[seed " << seed << "] random: candidate " << count << " training return "
              << outcome.train_return << " (" << elapsed() << " of " << budget << " s)\n";
    if (best_index < 0 || outcome.train_return > best_return) {
      best_index = count;
      best_return = outcome.train_return;
    }
    ++count;
  }
  const double search_seconds = elapsed();
  core::Rng best_draw(0);
  const darts::NetworkEdges best = draw_edges(best_index, best_draw);
  core::Rng retrain_rng = rng.split(1'000'000);
  auto cell = darts::discrete_policy<float, OpSet>(supernet_config(options), best, Walker::act_dim,
                                                   retrain_rng);
  std::ofstream(dir / "random_cell.txt") << cell.torso().to_string();
  std::cerr << "[seed " << seed << "] random: retraining the best of " << count << " candidates, "
            << options.retrain_steps << " steps\n";
  const Outcome retrain = train(cell, "random cell", config, options.retrain_steps,
                                {dir / "random_retrain_train.csv", true, stop},
                                options.eval_episodes, seed + 200, no_callback, no_resume);
  write_json(
      dir / "random.json",
      {{"retrain", to_json("random search cell", retrain, edges_text(best, options.num_inputs))},
       {"search_seconds", search_seconds},
       {"candidate_steps", options.candidate_steps},
       {"budget_seconds", budget},
       {"candidates", count}});
}

void run_mlp(const Options& options, const rl::PpoConfig& config, std::uint64_t seed,
             const fs::path& dir, const nasrl_examples::StopOnSignal& stop) {
  core::Rng init = core::Rng(seed).split(4);
  const std::vector<Index> hidden(config.policy_hidden.begin(), config.policy_hidden.end());
  MlpPolicy mlp(Walker::obs_dim, hidden, Walker::act_dim);
  mlp.init_orthogonal(init, std::sqrt(2.0), 0.01);
  std::string arch;
  for (Index w : hidden) arch += (arch.empty() ? "" : "-") + std::to_string(w);
  std::cerr << "[seed " << seed << "] mlp " << arch << ", " << options.retrain_steps << " steps\n";
  const Outcome outcome =
      train(mlp, "mlp", config, options.retrain_steps, {dir / "mlp_train.csv", true, stop},
            options.eval_episodes, seed + 200, no_callback, no_resume);
  write_json(dir / "mlp.json", {{"retrain", to_json("mlp " + arch, outcome, arch)}});
}

struct Row {
  std::string method;
  std::vector<double> params, returns, seconds, steps;
};

std::string mean_std(const std::vector<double>& values, int precision) {
  double mean = 0, square = 0;
  for (double v : values) mean += v / double(values.size());
  for (double v : values) square += (v - mean) * (v - mean) / double(values.size());
  std::ostringstream text;
  text << std::fixed << std::setprecision(precision) << mean << " ± " << std::sqrt(square);
  return text.str();
}

// Table, learning curves and α plot from every seed_<s> folder of the output folder.
void summarize(const Options& options, const fs::path& out) {
  std::vector<std::pair<std::uint64_t, fs::path>> seeds;
  for (const auto& entry : fs::directory_iterator(out))
    if (entry.is_directory() && entry.path().filename().string().rfind("seed_", 0) == 0)
      seeds.push_back({std::stoull(entry.path().filename().string().substr(5)), entry.path()});
  std::sort(seeds.begin(), seeds.end());
  core::require(!seeds.empty(), "darts_walker --summarize: no seed_<s> folder in '", out.string(),
                "'");
  std::map<std::string, Row> rows;
  std::vector<std::string> order;
  std::map<std::string, std::vector<double>> random_candidates;  // "n" and "steps" per seed
  auto add = [&](const nlohmann::json& j, double extra_seconds) {
    const std::string method = j["method"];
    if (!rows.count(method)) order.push_back(method);
    Row& row = rows[method];
    row.method = method;
    row.params.push_back(j["params"].get<double>());
    row.returns.push_back(j["eval_return"].get<double>());
    row.seconds.push_back(j["seconds"].get<double>() + extra_seconds);
    row.steps.push_back(j["env_steps"].get<double>());
  };
  for (const auto& [seed, dir] : seeds) {
    if (fs::exists(dir / "darts.json")) {
      const auto j = nlohmann::json::parse(std::ifstream(dir / "darts.json"));
      add(j["search"], 0);
      if (j.contains("retrain")) add(j["retrain"], j["search"]["seconds"].get<double>());
    }
    if (fs::exists(dir / "random.json")) {
      const auto j = nlohmann::json::parse(std::ifstream(dir / "random.json"));
      add(j["retrain"], j["search_seconds"].get<double>());
      random_candidates["n"].push_back(j["candidates"].get<double>());
      random_candidates["steps"].push_back(j["candidate_steps"].get<double>());
    }
    if (fs::exists(dir / "mlp.json"))
      add(nlohmann::json::parse(std::ifstream(dir / "mlp.json"))["retrain"], 0);
  }
  std::ostringstream md, csv;
  md << "| method | params | final return (mean ± std over seeds) | wall-clock s (incl. search) "
        "| env steps | seeds |\n|---|---|---|---|---|---|\n";
  csv << "method,params,return_mean_std,seconds_mean_std,env_steps,seeds\n";
  for (const auto& method : order) {
    const Row& row = rows[method];
    const std::string params = mean_std(row.params, 0), ret = mean_std(row.returns, 1),
                      secs = mean_std(row.seconds, 0);
    md << "| " << method << " | " << params << " | " << ret << " | " << secs << " | "
       << std::lround(row.steps[0]) << " | " << row.returns.size() << " |\n";
    csv << method << ",\"" << params << "\",\"" << ret << "\",\"" << secs << "\","
        << std::lround(row.steps[0]) << ',' << row.returns.size() << '\n';
  }
  if (!random_candidates["n"].empty())
    md << "\nRandom search trained " << mean_std(random_candidates["n"], 1)
       << " candidates per seed (" << std::lround(random_candidates["steps"].front())
       << " env steps each) within the supernet's search wall-clock.\n";
  md << "\nReturns: deterministic policy, " << options.eval_episodes
     << " evaluation episodes per seed (same start states for every method); the darts "
        "supernet row is the supernet itself before discretisation; wall-clock of the "
        "retrained rows includes their search.\n";
  std::ofstream(out / "table.md") << md.str();
  std::ofstream(out / "table.csv") << csv.str();
  std::cout << md.str();

  // Learning curves: training return (last 100 episodes) of every method and seed.
  const std::vector<std::pair<std::string, std::string>> curves{
      {"darts_search_train.csv", "darts supernet (search)"},
      {"darts_retrain_train.csv", "darts cell (retrain)"},
      {"random_retrain_train.csv", "random-search cell (retrain)"},
      {"mlp_train.csv", "mlp"}};
  std::ostringstream plot;
  plot << "set terminal pngcairo size 900,550\nset output '"
       << (out / "learning_curves.png").string()
       << "'\nset termoption noenhanced\nset datafile separator ','\nset key bottom right\nset "
          "xlabel 'env steps'\nset format x '%.1s%c'\n"
          "set ylabel 'training return (last 100 episodes)'\nset title 'darts_walker: "
       << seeds.size() << " seed(s)'\nplot ";
  bool first_plot = true;
  for (std::size_t c = 0; c < curves.size(); ++c) {
    bool titled = false;
    for (const auto& [seed, dir] : seeds) {
      const fs::path file = dir / curves[c].first;
      if (!fs::exists(file)) continue;
      plot << (first_plot ? "" : ", \\\n     ") << "'" << file.string()
           << "' every ::1 using 2:4 with lines lw 1.5 lc " << c + 1
           << (titled ? " notitle" : " title '" + curves[c].second + "'");
      first_plot = false;
      titled = true;
    }
  }
  plot << "\n";
  std::ofstream(out / "learning_curves.gp") << plot.str();
  nasrl_examples::run_gnuplot(out / "learning_curves.gp");

  // α's softmax weights over training, one panel per edge (seed Fig. 8 left), first seed.
  const fs::path alpha = seeds.front().second / "alpha_weights.csv";
  if (fs::exists(alpha)) {
    std::ifstream in(alpha);
    std::string header;
    std::getline(in, header);
    std::vector<std::string> columns;
    std::stringstream stream(header);
    for (std::string item; std::getline(stream, item, ',');) columns.push_back(item);
    const std::size_t edges = (columns.size() - 2) / OpSet::size;
    const std::size_t panel_cols = std::min<std::size_t>(edges, 5);
    const std::size_t panel_rows = (edges + panel_cols - 1) / panel_cols;
    std::ostringstream a;
    a << "set terminal pngcairo size " << 300 * panel_cols << "," << 260 * panel_rows + 40
      << "\nset output '" << (out / "alpha_weights.png").string()
      << "'\nset termoption noenhanced\nset datafile separator ','\nset format x '%.1s%c'\nset "
         "xtics font ',8'\nset yrange [0:*]\nset key top left font ',7'\n"
      << "set multiplot layout " << panel_rows << "," << panel_cols
      << " title 'softmax(α) per edge c<cell>_n<node>_from<state> over env steps, seed "
      << seeds.front().first << "'\n";
    for (std::size_t e = 0; e < edges; ++e) {
      const std::string name = columns[2 + e * OpSet::size];
      a << "set title '" << name.substr(0, name.rfind("_zero")) << "' font ',9'\n"
        << (e == 0 ? "set key\n" : "unset key\n") << "plot ";
      for (std::size_t o = 0; o < OpSet::size; ++o)
        a << (o ? ", " : "") << "'" << alpha.string()
          << "' every ::1 using 2:" << 3 + e * OpSet::size + o << " with lines lw 1.5 title '"
          << OpSet::names[o] << "'";
      a << "\n";
    }
    a << "unset multiplot\n";
    std::ofstream(out / "alpha_weights.gp") << a.str();
    nasrl_examples::run_gnuplot(out / "alpha_weights.gp");
  }
  if (fs::exists(seeds.front().second / "cell.dot"))
    fs::copy_file(seeds.front().second / "cell.dot", out / "cell.dot",
                  fs::copy_options::overwrite_existing);
}

// Whether `method` of the seed folder `dir` has finished: its results are written last.
bool finished(const std::string& method, const fs::path& dir) {
  if (method != "darts") return fs::exists(dir / (method + ".json"));
  return fs::exists(dir / "darts.json") &&
         nlohmann::json::parse(std::ifstream(dir / "darts.json")).contains("retrain");
}

rl::PpoConfig walker_defaults() {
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

}  // namespace

int main(int argc, char** argv) {
  rl::PpoConfig config = walker_defaults();
  Options options;
  CLI::App app{
      "RL-DARTS on the Bullet walker: supernet search with PPO, discretisation, retraining; "
      "against a fixed MLP and random search with the same wall-clock."};
  app.add_option("--seeds", options.seeds, "run seeds (override --seed)")->capture_default_str();
  app.add_option("--methods", options.methods, "darts, random (after darts), mlp")
      ->capture_default_str();
  app.add_option("--search-steps", options.search_steps, "supernet training env steps")
      ->capture_default_str();
  app.add_option("--retrain-steps", options.retrain_steps,
                 "env steps of every retraining and of the MLP")
      ->capture_default_str();
  app.add_option("--candidate-steps", options.candidate_steps,
                 "env steps per random-search candidate")
      ->capture_default_str();
  app.add_option("--alpha-lr", options.alpha_learning_rate,
                 "initial learning rate of α (follows the schedule with θ's); 0: --lr")
      ->capture_default_str();
  app.add_option("--width", options.width, "features per cell state")->capture_default_str();
  app.add_option("--cells", options.num_cells, "stacked cells")->capture_default_str();
  app.add_option("--cell-inputs", options.num_inputs, "inputs per cell (1 or 2)")
      ->capture_default_str();
  app.add_option("--keep", options.keep, "K, edges kept per node by δ(α)")->capture_default_str();
  app.add_option("--temperature", options.temperature, "softmax temperature of α")
      ->capture_default_str();
  app.add_option("--eval-episodes", options.eval_episodes, "deterministic evaluation episodes")
      ->capture_default_str();
  app.add_option("--out", options.out, "output folder")->capture_default_str();
  app.add_flag("--summarize", options.summarize,
               "only write table, plots and cell.dot from the seed folders in --out");
  nasrl_examples::add_ppo_config_options(app, config);
  CLI11_PARSE(app, argc, argv);

  try {
    const nasrl_examples::StopOnSignal stop(true);
    const fs::path out = options.out;
    fs::create_directories(out);
    if (!options.summarize) {
      for (const auto& method : options.methods)
        core::require(method == "darts" || method == "random" || method == "mlp", "--methods: '",
                      method, "' is unknown, expected darts, random or mlp");
      for (std::uint64_t seed : options.seeds) {
        const fs::path dir = out / ("seed_" + std::to_string(seed));
        fs::create_directories(dir);
        config.seed = seed;
        rl::save_config(config, dir / "config.json");
        for (const auto& method : options.methods) {
          if (finished(method, dir)) {
            std::cerr << "darts_walker: " << method << " of seed " << seed << " is done, skipped\n";
            continue;
          }
          if (method == "darts") run_darts(options, config, seed, dir, stop);
          if (method == "random") run_random(options, config, seed, dir, stop);
          if (method == "mlp") run_mlp(options, config, seed, dir, stop);
        }
      }
    }
    summarize(options, out);
  } catch (const nasrl_examples::StoppedBySignal& stopped) {
    std::cerr << stopped.message << "\n";
    return 0;
  } catch (const std::exception& error) {
    std::cerr << "darts_walker: " << error.what() << "\n";
    return 1;
  }
  return 0;
}
