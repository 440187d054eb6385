// sparse_walker — the study of seed 003 on the Bullet walker: eight policy architectures
// (dense 64-64 tanh, + L1, sparse init 50 % / 70 %, binary tree (2) and (4-3), softmax and remoid
// attention) trained with the same PPO hyperparameters (rl-baselines-zoo BipedalWalker PPO2),
// several seeds each, then evaluated on 100 episodes: return, falls, LDLJ smoothness of the motor
// torques, sparsity of the hidden layers.
//   sparse_walker --steps 500000 --seeds 1 2 3 --out runs/sparse_walker
//   sparse_walker --archs tree2 tree43 --seeds 1 --out runs/sparse_walker   # a subset
//   sparse_walker --summary-only --out runs/sparse_walker                   # table and plots
// A run whose results.json exists is skipped, so several processes can share one study folder
// (each given its own --archs / --seeds) and a stopped study continues where it was: a run writes
// checkpoint.ckpt every --checkpoint-every iterations (and on Ctrl-C / SIGTERM, which stop the
// study after the current iteration), and the same command resumes it from there, bitwise as if
// it had not stopped.
// Outputs in --out: <arch>/seed<k>/{config.json,train.csv,sparsity.csv,results.json}, then
// summary.csv, summary.md, learning_curves.png, sparsity_h1.png, sparsity_h2.png and the CSVs
// behind the plots (means over seeds).

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "../common/help_format.hpp"
#include "../common/output_files.hpp"
#include "../common/ppo_cli.hpp"
#include "../common/seed_stats.hpp"
#include "../common/stop_on_signal.hpp"
#include "nasrl/core/csv_rows.hpp"
#include "nasrl/env/bullet/walker.hpp"
#include "nasrl/eval/evaluate.hpp"
#include "nasrl/eval/smoothness.hpp"
#include "nasrl/eval/sparsity.hpp"
#include "nasrl/nn/dynamic_mlp.hpp"
#include "nasrl/nn/sparse/attention_dense.hpp"
#include "nasrl/nn/sparse/l1_penalized.hpp"
#include "nasrl/nn/sparse/regularisation.hpp"
#include "nasrl/nn/sparse/stacked_mlp.hpp"
#include "nasrl/nn/sparse/tree_mlp.hpp"
#include "nasrl/rl/config_json.hpp"
#include "nasrl/rl/ppo.hpp"

namespace fs = std::filesystem;
using namespace nasrl;
using Walker = env::bullet::Walker;

namespace {

using DenseMlp = nn::DynamicMlp<float, nn::Tanh>;
using L1Mlp = nn::sparse::L1Penalized<DenseMlp>;
using Tree = nn::sparse::TreeMlp<float, nn::Tanh>;
using SoftmaxMlp =
    nn::sparse::StackedMlp<float,
                           nn::sparse::SoftmaxAttentionDense<float, Dynamic, Dynamic, nn::Tanh>>;
using RemoidMlp =
    nn::sparse::StackedMlp<float,
                           nn::sparse::RemoidAttentionDense<float, Dynamic, Dynamic, nn::Tanh>>;

const std::vector<std::string> all_archs = {"dense", "l1",     "sparse50", "sparse70",
                                            "tree2", "tree43", "softmax",  "remoid"};
constexpr Index dense_weights = 14 * 64 + 64 * 64 + 64 * 4;  // the seed's 5 248
constexpr double hidden_gain = 1.4142135623730951;           // sqrt(2), as PPO2's MlpPolicy
constexpr double output_gain = 0.01;

struct StudyOptions {
  double l1_lambda = 1e-4;
  double softmax_k = 4.0;
  double softmax_temperature = 1.0;
  double remoid_slope = 2.0;
  int eval_episodes = 100;
  std::uint64_t eval_seed = 20261212;  // the same 100 terrains and starts for every run
};

// The weights each hidden layer applies (outputs x inputs), for the sparsity metric.
std::vector<Matrix<double>> applied_hidden_weights(const DenseMlp& policy) {
  std::vector<Matrix<double>> weights;
  for (std::size_t l = 0; l + 1 < policy.num_layers(); ++l)
    weights.push_back(policy.weight(l).value.cast<double>());
  return weights;
}
std::vector<Matrix<double>> applied_hidden_weights(const L1Mlp& policy) {
  return applied_hidden_weights(policy.model());
}
template <class Hidden>
std::vector<Matrix<double>> applied_hidden_weights(
    const nn::sparse::StackedMlp<float, Hidden>& policy) {
  std::vector<Matrix<double>> weights;
  for (std::size_t l = 0; l < policy.num_hidden(); ++l) {
    if constexpr (requires { policy.hidden(l).effective_weight(); })
      weights.push_back(policy.hidden(l).effective_weight().template cast<double>());
    else
      weights.push_back(policy.hidden(l).weight.value.template cast<double>());  // masked: zeros
  }
  return weights;
}

// Weights that exist (biases and attention logits not counted) and all trainable parameters
// that exist (a masked layer stores its absent weights but they are not parameters).
struct Size {
  Index weights = 0;
  Index params = 0;
};
Size size_of(DenseMlp& policy) {
  return {dense_weights, core::num_params(policy)};
}
Size size_of(L1Mlp& policy) {
  return size_of(policy.model());
}
Size size_of(Tree& policy) {
  Index biases = policy.output_layer().bias.size();
  for (std::size_t l = 0; l < policy.num_hidden(); ++l) biases += policy.hidden(l).bias.size();
  return {policy.connections(), policy.connections() + biases};
}
template <class Hidden>
Size size_of(nn::sparse::StackedMlp<float, Hidden>& policy) {
  return {dense_weights, core::num_params(policy)};
}

std::vector<std::string> layer_names(std::size_t count) {
  std::vector<std::string> names;
  for (std::size_t l = 0; l < count; ++l) names.push_back("h" + std::to_string(l + 1));
  return names;
}

// The sparsity rows of the run so far: those of an earlier sitting (read back, up to the
// checkpoint it resumed from) and this sitting's.
struct SparsityLog {
  std::string earlier_rows;
  eval::SparsityRecorder recorder;

  void write(const fs::path& path) const {
    const std::string text = recorder.csv();
    const std::size_t body = text.find('\n') + 1;
    nasrl_examples::write_text(path, text.substr(0, body) + earlier_rows + text.substr(body));
  }
};

// Trains one architecture with one seed, evaluates it and writes the run folder; continues from
// the folder's checkpoint when an earlier sitting left one.
template <class Policy>
void train_and_evaluate(const std::string& arch, Policy policy, rl::PpoConfig config, long steps,
                        const StudyOptions& study, const fs::path& dir,
                        const nasrl_examples::StopOnSignal& stop) {
  fs::create_directories(dir);
  config.csv_log = (dir / "train.csv").string();
  config.checkpoint = (dir / "checkpoint.ckpt").string();
  rl::save_config(config, dir / "config.json");
  const Size size = size_of(policy);
  env::VecEnv<Walker> envs(config.num_envs, config.seed, config.env_threads);
  rl::Ppo<Walker, float, Policy> trainer(config, std::move(policy), envs,
                                         core::Rng{config.seed}.split(1), arch);
  const auto weights = [&] { return applied_hidden_weights(trainer.actor().policy(0)); };
  SparsityLog sparsity{{}, eval::SparsityRecorder(layer_names(weights().size()))};
  if (fs::exists(config.checkpoint)) {
    trainer.load_checkpoint(config.checkpoint);  // also cuts train.csv back to the checkpoint
    // The checkpoint's own row comes from the recorder below, from the restored weights.
    sparsity.earlier_rows = core::csv_rows_up_to(dir / "sparsity.csv", trainer.env_steps() - 1);
    std::cerr << "sparse_walker: " << dir.string() << " resumed at " << trainer.env_steps()
              << " env steps\n";
  }
  sparsity.recorder.record(trainer.env_steps(), weights());
  trainer.train(steps, [&](const rl::IterationStats& stats) {
    sparsity.recorder.record(stats.env_steps, weights());
    sparsity.write(dir / "sparsity.csv");  // every row up to the checkpoint survives a crash
    stop.poll(trainer);
  });
  sparsity.write(dir / "sparsity.csv");
  stop.finish(trainer, "sparse_walker", "run the same command to continue");

  env::VecEnv<Walker> eval_envs(study.eval_episodes, config.seed + 1000, config.env_threads);
  eval::EvalOptions options;
  options.episodes = study.eval_episodes;
  options.seed = study.eval_seed;
  constexpr double control_dt = 1.0 / Walker::Spec::fps;
  const auto row = eval::evaluate_policy(
      trainer.actor().policy(0), eval_envs, trainer.obs_norm(), options,
      [&](const std::vector<env::bullet::WalkerInfo>& infos) {
        std::map<std::string, double> metrics{{"fell", infos.back().fell ? 1.0 : 0.0},
                                              {"x_distance", infos.back().x_distance}};
        if (infos.size() >= 4) {
          Matrix<double> torques(Walker::act_dim, static_cast<Index>(infos.size()));
          for (std::size_t t = 0; t < infos.size(); ++t)
            for (Index m = 0; m < Walker::act_dim; ++m)
              torques(m, static_cast<Index>(t)) =
                  infos[t].joint_torques[static_cast<std::size_t>(m)];
          const auto smoothness = eval::mean_ldlj({torques}, control_dt);
          if (smoothness.trajectories > 0) metrics["ldlj"] = smoothness.mean_ldlj;
        }
        return metrics;
      });
  const auto& final_record = sparsity.recorder.records().back();
  nlohmann::json results{
      {"arch", arch},
      {"seed", config.seed},
      {"hidden", row.arch},
      {"weights", size.weights},
      {"weight_fraction_of_dense", static_cast<double>(size.weights) / dense_weights},
      {"params", size.params},
      {"env_steps", trainer.env_steps()},
      {"final_training_return", trainer.last_stats().mean_episode_return},
      {"eval_episodes", row.episodes},
      {"mean_return", row.mean_return},
      {"std_return", row.std_return},
      {"falls", std::lround(row.metrics.at("fell") * row.episodes)},
      {"mean_x_distance", row.metrics.at("x_distance")},
      {"ldlj", row.metrics.contains("ldlj") ? row.metrics.at("ldlj") : NAN},
      {"final_sparsity", final_record.layer_sparsity},
      {"final_zero_fraction", final_record.zero_fraction}};
  nasrl_examples::write_text(dir / "results.json", results.dump(2) + "\n");
  std::cerr << "sparse_walker: " << arch << " seed " << config.seed << ": return "
            << row.mean_return << " +- " << row.std_return << ", falls "
            << results["falls"].get<long>() << "/" << row.episodes << "\n";
}

void run_one(const std::string& arch, const rl::PpoConfig& config, long steps,
             const StudyOptions& study, const fs::path& dir,
             const nasrl_examples::StopOnSignal& stop) {
  core::Rng init = core::Rng{config.seed}.split(0);
  auto dense = [&] {
    DenseMlp mlp(Walker::obs_dim, {64, 64}, Walker::act_dim);
    mlp.init_orthogonal(init, hidden_gain, output_gain);
    return mlp;
  };
  if (arch == "dense") return train_and_evaluate(arch, dense(), config, steps, study, dir, stop);
  if (arch == "l1")
    return train_and_evaluate(arch, L1Mlp(dense(), study.l1_lambda, {{0, 1}}), config, steps, study,
                              dir, stop);
  if (arch == "sparse50" || arch == "sparse70") {
    DenseMlp mlp = dense();
    const double fraction = arch == "sparse50" ? 0.5 : 0.7;
    for (std::size_t l = 0; l < 2; ++l)
      nn::sparse::zero_random_fraction(mlp.weight(l).value, init, fraction);
    return train_and_evaluate(arch, std::move(mlp), config, steps, study, dir, stop);
  }
  if (arch == "tree2" || arch == "tree43") {
    // The seed's trees: 7 pairs x 10 units, three layers combining pairs; 4 tuples of (up to) 4
    // inputs x 17 units = 68, then triples of units with disjoint inputs.
    Tree tree(arch == "tree2" ? nn::sparse::binary_tree(Walker::obs_dim, {2, 2, 2}, 10)
                              : nn::sparse::binary_tree(Walker::obs_dim, {4, 3}, 17),
              Walker::act_dim);
    tree.init_orthogonal(init, hidden_gain, output_gain);
    return train_and_evaluate(arch, std::move(tree), config, steps, study, dir, stop);
  }
  if (arch == "softmax") {
    const nn::sparse::SoftmaxAttention attention{.expected_inputs = study.softmax_k,
                                                 .temperature = study.softmax_temperature};
    std::vector<SoftmaxMlp::HiddenLayer> hidden;
    hidden.emplace_back(Walker::obs_dim, 64, attention);
    hidden.emplace_back(64, 64, attention);
    SoftmaxMlp policy(std::move(hidden), Walker::act_dim);
    policy.init_orthogonal(init, hidden_gain, output_gain);
    return train_and_evaluate(arch, std::move(policy), config, steps, study, dir, stop);
  }
  if (arch == "remoid") {
    const nn::sparse::RemoidAttention attention{.slope = study.remoid_slope};
    std::vector<RemoidMlp::HiddenLayer> hidden;
    hidden.emplace_back(Walker::obs_dim, 64, attention);
    hidden.emplace_back(64, 64, attention);
    RemoidMlp policy(std::move(hidden), Walker::act_dim);
    policy.init_orthogonal(init, hidden_gain, output_gain);
    return train_and_evaluate(arch, std::move(policy), config, steps, study, dir, stop);
  }
  core::fail("sparse_walker: architecture '", arch, "' is unknown, expected one of dense, l1, ",
             "sparse50, sparse70, tree2, tree43, softmax, remoid");
}

// --- summary over the runs found in the study folder --------------------------------------

struct Curve {
  std::vector<double> x;
  std::vector<std::vector<double>> columns;  // one per value column
};

// Reads numeric columns `wanted` (by header name) of a CSV; rows with a non-finite value kept as
// NaN.
Curve read_columns(const fs::path& path, const std::string& x_name,
                   const std::vector<std::string>& wanted) {
  std::ifstream in(path);
  core::require(static_cast<bool>(in), "sparse_walker: cannot read '", path.string(), "'");
  std::string line;
  std::getline(in, line);
  std::vector<std::string> header;
  std::stringstream head(line);
  for (std::string cell; std::getline(head, cell, ',');) header.push_back(cell);
  auto column_of = [&](const std::string& name) {
    const auto found = std::find(header.begin(), header.end(), name);
    core::require(found != header.end(), "sparse_walker: '", path.string(), "' has no column '",
                  name, "'");
    return static_cast<std::size_t>(found - header.begin());
  };
  const std::size_t x_column = column_of(x_name);
  std::vector<std::size_t> columns;
  for (const auto& name : wanted) columns.push_back(column_of(name));
  Curve curve;
  curve.columns.resize(wanted.size());
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::stringstream row(line);
    for (std::string cell; std::getline(row, cell, ',');) cells.push_back(cell);
    if (cells.size() < header.size()) continue;
    auto number = [](const std::string& text) {
      try {
        return std::stod(text);
      } catch (const std::exception&) {
        return double(NAN);
      }
    };
    curve.x.push_back(number(cells[x_column]));
    for (std::size_t c = 0; c < columns.size(); ++c)
      curve.columns[c].push_back(number(cells[columns[c]]));
  }
  return curve;
}

using nasrl_examples::mean_of;
using nasrl_examples::std_of;

// Mean over the seeds' curves, row by row (the runs of one study share their x values); rows up
// to the shortest curve.
Curve mean_curve(const std::vector<Curve>& curves) {
  Curve mean;
  if (curves.empty()) return mean;
  std::size_t rows = curves.front().x.size();
  for (const auto& c : curves) rows = std::min(rows, c.x.size());
  mean.x.assign(curves.front().x.begin(), curves.front().x.begin() + static_cast<long>(rows));
  mean.columns.assign(curves.front().columns.size(), std::vector<double>(rows, 0.0));
  for (std::size_t c = 0; c < mean.columns.size(); ++c)
    for (std::size_t r = 0; r < rows; ++r) {
      std::vector<double> values;
      for (const auto& curve : curves)
        if (std::isfinite(curve.columns[c][r])) values.push_back(curve.columns[c][r]);
      mean.columns[c][r] = mean_of(values);
    }
  return mean;
}

void write_curve(const Curve& curve, const std::vector<std::string>& names, const fs::path& path) {
  std::ostringstream out;
  out << "env_steps";
  for (const auto& name : names) out << ',' << name;
  out << '\n';
  for (std::size_t r = 0; r < curve.x.size(); ++r) {
    out << eval::detail::csv_number(curve.x[r]);
    for (const auto& column : curve.columns) out << ',' << eval::detail::csv_number(column[r]);
    out << '\n';
  }
  nasrl_examples::write_text(path, out.str());
}

std::string fixed(double value, int digits) {
  if (!std::isfinite(value)) return "n/a";
  std::ostringstream out;
  out.setf(std::ios::fixed);
  out.precision(digits);
  out << value;
  return out.str();
}

void summarise(const fs::path& out) {
  std::ostringstream csv, md;
  csv << "arch,seeds,weights,weight_fraction_of_dense,params,env_steps,mean_return,"
         "std_return_across_seeds,mean_episode_std,training_return,training_return_std,falls_per_"
         "100,"
         "ldlj,sparsity_h1,sparsity_h2,sparsity_h3\n";
  md << "| architecture | seeds | weights (% of dense) | params | return (100 episodes), mean ± "
        "std "
        "over seeds | training return (last 100 episodes) | falls / 100 | LDLJ | sparsity h1 | "
        "sparsity h2 "
        "|\n"
     << "|---|---|---|---|---|---|---|---|---|---|\n";
  std::string curve_plot, sparsity_plot[2];
  std::map<std::string, double> mean_return_of;
  std::map<std::string, double> weight_fraction_of;
  for (const auto& arch : all_archs) {
    const fs::path arch_dir = out / arch;
    if (!fs::exists(arch_dir)) continue;
    std::vector<nlohmann::json> runs;
    std::vector<Curve> returns, sparsities;
    for (const auto& entry : fs::directory_iterator(arch_dir)) {
      const fs::path results = entry.path() / "results.json";
      if (!fs::exists(results)) continue;
      runs.push_back(nasrl_examples::read_json(results));
      returns.push_back(
          read_columns(entry.path() / "train.csv", "env_steps", {"mean_episode_return"}));
      const std::size_t layers = runs.back()["final_sparsity"].size();
      std::vector<std::string> names;
      for (std::size_t l = 0; l < layers; ++l)
        names.push_back("h" + std::to_string(l + 1) + "_sparsity");
      sparsities.push_back(read_columns(entry.path() / "sparsity.csv", "env_steps", names));
    }
    if (runs.empty()) continue;
    std::vector<double> mean_returns, training_returns, episode_stds, falls, ldljs,
        final_sparsity[3];
    for (const auto& run : runs) {
      mean_returns.push_back(run["mean_return"].get<double>());
      training_returns.push_back(run["final_training_return"].get<double>());
      episode_stds.push_back(run["std_return"].get<double>());
      falls.push_back(run["falls"].get<double>() * 100.0 / run["eval_episodes"].get<double>());
      if (run["ldlj"].is_number()) ldljs.push_back(run["ldlj"].get<double>());
      const auto& sparsity = run["final_sparsity"];
      for (std::size_t l = 0; l < std::min<std::size_t>(3, sparsity.size()); ++l)
        final_sparsity[l].push_back(sparsity[l].get<double>());
    }
    const auto& first = runs.front();
    const double fraction = first["weight_fraction_of_dense"].get<double>();
    mean_return_of[arch] = mean_of(mean_returns);
    weight_fraction_of[arch] = fraction;
    csv << arch << ',' << runs.size() << ',' << first["weights"].get<long>() << ','
        << eval::detail::csv_number(fraction) << ',' << first["params"].get<long>() << ','
        << first["env_steps"].get<long>() << ',' << eval::detail::csv_number(mean_of(mean_returns))
        << ',' << eval::detail::csv_number(std_of(mean_returns)) << ','
        << eval::detail::csv_number(mean_of(episode_stds)) << ','
        << eval::detail::csv_number(mean_of(training_returns)) << ','
        << eval::detail::csv_number(std_of(training_returns)) << ','
        << eval::detail::csv_number(mean_of(falls)) << ','
        << eval::detail::csv_number(mean_of(ldljs));
    for (const auto& s : final_sparsity)
      csv << ',' << (s.empty() ? "" : eval::detail::csv_number(mean_of(s)));
    csv << '\n';
    md << "| " << arch << " (" << first["hidden"].get<std::string>() << ") | " << runs.size()
       << " | " << first["weights"].get<long>() << " (" << fixed(100 * fraction, 1) << " %) | "
       << first["params"].get<long>() << " | " << fixed(mean_of(mean_returns), 1) << " ± "
       << fixed(std_of(mean_returns), 1) << " | " << fixed(mean_of(training_returns), 1) << " ± "
       << fixed(std_of(training_returns), 1) << " | " << fixed(mean_of(falls), 1) << " | "
       << fixed(mean_of(ldljs), 2) << " | " << fixed(mean_of(final_sparsity[0]), 3) << " | "
       << fixed(mean_of(final_sparsity[1]), 3) << " |\n";

    write_curve(mean_curve(returns), {"mean_episode_return"}, out / ("curve_" + arch + ".csv"));
    const Curve sparsity = mean_curve(sparsities);
    std::vector<std::string> names;
    for (std::size_t l = 0; l < sparsity.columns.size(); ++l)
      names.push_back("h" + std::to_string(l + 1) + "_sparsity");
    write_curve(sparsity, names, out / ("sparsity_" + arch + ".csv"));
    const std::string title =
        arch + " (" + std::to_string(runs.size()) + (runs.size() == 1 ? " seed)" : " seeds)");
    curve_plot += std::string(curve_plot.empty() ? "plot " : ", ") + "'" +
                  (out / ("curve_" + arch + ".csv")).string() +
                  "' every ::1 using 1:2 with lines lw 2 title '" + title + "'";
    for (int l = 0; l < 2; ++l)
      sparsity_plot[l] += std::string(sparsity_plot[l].empty() ? "plot " : ", ") + "'" +
                          (out / ("sparsity_" + arch + ".csv")).string() +
                          "' every ::1 using 1:" + std::to_string(l + 2) +
                          " with lines lw 2 title '" + arch + "'";
  }
  nasrl_examples::write_text(out / "summary.csv", csv.str());
  if (mean_return_of.contains("dense")) {
    const double dense = mean_return_of.at("dense");
    md << "\nReturn relative to dense (mean over seeds; returns can be negative, so this is "
          "the difference in units of |dense|):\n";
    for (const auto& [arch, value] : mean_return_of)
      md << "- " << arch << ": " << fixed(value - dense, 1) << " ("
         << fixed(100.0 * (value - dense) / std::abs(dense), 1) << " % of |dense|), weights "
         << fixed(100.0 * weight_fraction_of.at(arch), 1) << " %\n";
    for (const char* tree : {"tree2", "tree43"})
      if (mean_return_of.contains(tree)) {
        const double value = mean_return_of.at(tree);
        // "Kept >= 95 % of the dense return": value >= dense - 0.05 |dense| (the same as
        // value >= 0.95 dense for a positive dense return, and meaningful for a negative one).
        const bool kept = value >= dense - 0.05 * std::abs(dense);
        md << "\n"
           << tree << " " << (kept ? "KEPT" : "did NOT keep") << " >= 95 % of the dense return ("
           << fixed(value, 1) << " vs " << fixed(dense, 1) << ") with "
           << fixed(100.0 * weight_fraction_of.at(tree), 1) << " % of its weights ("
           << (weight_fraction_of.at(tree) <= 0.2 ? "<=" : ">") << " 20 %).\n";
      }
  }
  nasrl_examples::write_text(out / "summary.md", md.str());
  std::cout << md.str();

  if (curve_plot.empty()) return;
  const fs::path script = out / "plots.gp";
  std::ofstream gp(script);
  gp << "set terminal pngcairo size 900,550\nset datafile separator ','\nset key outside right\n"
        "set xlabel 'env steps'\n"
     << "set output '" << (out / "learning_curves.png").string()
     << "'\nset ylabel 'training return, last 100 episodes (mean over seeds)'\n"
     << curve_plot << "\n";
  for (int l = 0; l < 2; ++l)
    gp << "set output '" << (out / ("sparsity_h" + std::to_string(l + 1) + ".png")).string()
       << "'\nset ylabel 'hidden layer " << l + 1
       << " sparsity (mean over seeds)'\nset yrange [0:1]\n"
       << sparsity_plot[l] << "\nunset yrange\n";
  gp.close();
  nasrl_examples::run_gnuplot(script);
}

}  // namespace

int main(int argc, char** argv) {
  // rl-baselines-zoo BipedalWalker PPO2 (SB2 defaults where the zoo sets nothing: value clipped
  // with the policy's clip range, max_grad_norm 0.5, Adam eps 1e-5, constant learning rate).
  rl::PpoConfig config;
  config.num_envs = 16;
  config.rollout_steps = 2048;
  config.env_threads = 1;
  config.epochs = 10;
  config.minibatches = 32;
  config.learning_rate = 2.5e-4;
  config.lr_schedule = core::Schedule::constant;
  config.entropy_coef = 0.001;
  config.gamma = 0.99;
  config.gae_lambda = 0.95;
  config.clip = 0.2;
  config.value_clip = 0.2;
  config.value_coef = 0.5;
  config.max_grad_norm = 0.5;
  config.adam_epsilon = 1e-5;
  config.normalize_observations = true;
  config.normalize_returns = true;
  config.initial_log_std = 0.0;

  long steps = 6'000'000;
  std::vector<std::string> archs = all_archs;
  std::vector<std::uint64_t> seeds = {1, 2, 3};
  std::string out_dir = "out/sparse_walker";
  bool summary_only = false;
  StudyOptions study;
  CLI::App app{"Seed 003's sparse-policy study on the Bullet walker (8 architectures x seeds)."};
  nasrl_examples::use_help_format(app);
  app.add_option("--steps", steps, "environment steps per run")
      ->capture_default_str()
      ->group("Run");
  app.add_option("--archs", archs,
                 "architectures: dense l1 sparse50 sparse70 tree2 tree43 softmax remoid")
      ->capture_default_str()
      ->group("Sparse policies");
  app.add_option("--seeds", seeds, "seeds, one run per architecture and seed (each run's --seed)")
      ->capture_default_str()
      ->group("Run");
  app.add_option("--out", out_dir, "study folder")->capture_default_str()->group("Run");
  app.add_flag("--summary-only", summary_only, "only rebuild the table and plots from the runs")
      ->group("Run");
  app.add_option("--l1-lambda", study.l1_lambda, "L1 coefficient (added once per minibatch)")
      ->capture_default_str()
      ->group("Sparse policies");
  app.add_option("--softmax-k", study.softmax_k, "softmax attention: expected inputs k")
      ->capture_default_str()
      ->group("Sparse policies");
  app.add_option("--softmax-temperature", study.softmax_temperature, "softmax attention: tau")
      ->capture_default_str()
      ->group("Sparse policies");
  app.add_option("--remoid-slope", study.remoid_slope, "remoid attention: slope a")
      ->capture_default_str()
      ->group("Sparse policies");
  app.add_option("--eval-episodes", study.eval_episodes, "evaluation episodes per run")
      ->capture_default_str()
      ->group("Evaluation");
  nasrl_examples::add_ppo_config_options(app, config);
  CLI11_PARSE(app, argc, argv);

  try {
    const fs::path out = out_dir;
    fs::create_directories(out);
    const nasrl_examples::StopOnSignal stop(true);
    if (!summary_only)
      for (const auto& arch : archs)
        for (const auto seed : seeds) {
          const fs::path dir = out / arch / ("seed" + std::to_string(seed));
          if (fs::exists(dir / "results.json")) {
            std::cerr << "sparse_walker: " << dir.string() << " is done, skipped\n";
            continue;
          }
          rl::PpoConfig run_config = config;
          run_config.seed = seed;
          run_one(arch, run_config, steps, study, dir, stop);
        }
    summarise(out);
  } catch (const nasrl_examples::StoppedBySignal& stopped) {
    std::cerr << stopped.message << "\n";
  } catch (const std::exception& error) {
    std::cerr << "sparse_walker: " << error.what() << "\n";
    return 1;
  }
  return 0;
}
