#pragma once
// The RL-DARTS study's results (darts_study.hpp): one Outcome per trained policy, written as JSON
// per seed, and the summary over the seed folders of an output folder — table.md/csv (every
// method), spread.md/csv (the spread cells: how much architecture matters), learning curves,
// α weights, the first seed's cell.

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "nasrl/core/error.hpp"
#include "nasrl/nn/darts/op.hpp"
#include "nasrl/nn/darts/random_search.hpp"
#include "output_files.hpp"

namespace nasrl_examples::darts_study {

namespace fs = std::filesystem;
using OpSet = nasrl::nn::darts::DefaultOpSet;

struct Outcome {
  double seconds = 0;         // wall-clock of the training, every sitting
  double cpu_seconds = 0;     // process CPU time of the training, every sitting
  double train_return = NAN;  // mean of the last 100 training episodes
  double eval_return = NAN;
  double eval_std = NAN;
  std::map<std::string, double> metrics;  // the task's evaluation metrics (episode means)
  long env_steps = 0;
  nasrl::Index params = 0;
};

inline nlohmann::json to_json(const std::string& method, const Outcome& o,
                              const std::string& arch) {
  return {{"method", method},
          {"params", o.params},
          {"seconds", o.seconds},
          {"cpu_seconds", o.cpu_seconds},
          {"env_steps", o.env_steps},
          {"train_return", o.train_return},
          {"eval_return", o.eval_return},
          {"eval_std", o.eval_std},
          {"metrics", o.metrics},
          {"arch", arch}};
}

// Through write_text: a reader never sees half a file, and processes that run other methods of
// the same seed do not share the temporary.
inline void write_json(const fs::path& path, const nlohmann::json& json) {
  write_text(path, json.dump(2) + "\n");
}

// One line per network, e.g. "c0: node0 <- in0 (relu); node1 <- in0 (skip), node0 (tanh)".
inline std::string edges_text(const nasrl::nn::darts::NetworkEdges& cells,
                              nasrl::Index num_inputs) {
  auto state = [&](nasrl::Index s) {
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

struct MeanStd {
  double mean = 0, std = 0;  // population standard deviation
};

inline MeanStd mean_std(const std::vector<double>& values) {
  MeanStd result;
  for (double v : values) result.mean += v / double(values.size());
  for (double v : values)
    result.std += (v - result.mean) * (v - result.mean) / double(values.size());
  result.std = std::sqrt(result.std);
  return result;
}

inline std::string format(const std::vector<double>& values, int precision) {
  const MeanStd m = mean_std(values);
  std::ostringstream text;
  text << std::fixed << std::setprecision(precision) << m.mean;
  if (m.std * std::pow(10.0, precision) >= 0.5) text << " ± " << m.std;  // not a rounding's ± 0
  return text.str();
}

// Seconds to a tenth below 100 s (Pendulum trainings take one or two), whole above.
inline std::string format_seconds(const std::vector<double>& values) {
  return format(values, mean_std(values).mean < 100 ? 1 : 0);
}

namespace detail {

// A method's results over seeds; seconds, CPU seconds and env steps include its search.
struct Row {
  std::vector<double> params, returns, seconds, cpu_seconds, steps;
  std::map<std::string, std::vector<double>> metrics;
};

inline void add_outcome(Row& row, const nlohmann::json& j, nlohmann::json search) {
  if (!search.is_object()) search = nlohmann::json::object();  // no search
  row.params.push_back(j["params"].get<double>());
  row.returns.push_back(j["eval_return"].get<double>());
  row.seconds.push_back(j["seconds"].get<double>() + search.value("seconds", 0.0));
  row.cpu_seconds.push_back(j["cpu_seconds"].get<double>() + search.value("cpu_seconds", 0.0));
  row.steps.push_back(j["env_steps"].get<double>() + search.value("env_steps", 0.0));
  for (const auto& [name, value] : j["metrics"].items())
    row.metrics[name].push_back(value.get<double>());
}

inline std::string metric_header(const std::set<std::string>& names) {
  std::string text;
  for (const auto& name : names) text += " " + name + " |";
  return text;
}

inline std::string metric_rule(const std::set<std::string>& names) {
  std::string text;
  for (std::size_t k = 0; k < names.size(); ++k) text += "---|";
  return text;
}

inline std::string metric_cells(const Row& row, const std::set<std::string>& names) {
  std::string text;
  for (const auto& name : names)
    text += " " + (row.metrics.count(name) ? format(row.metrics.at(name), 3) : "") + " |";
  return text;
}

// The spread cells (cells/cell_<i>.json of every seed): per cell its returns over seeds; the
// spread is the standard deviation of the cells' mean returns, against the seed-to-seed standard
// deviation of one cell (the mean over cells, and the largest).
inline std::string spread_section(const std::vector<std::pair<std::uint64_t, fs::path>>& seeds,
                                  const fs::path& out, const std::set<std::string>& names) {
  std::map<int, Row> cells;
  std::map<int, std::string> arch;
  for (const auto& [seed, dir] : seeds) {
    if (!fs::exists(dir / "cells")) continue;
    for (const auto& entry : fs::directory_iterator(dir / "cells")) {
      const std::string file = entry.path().filename().string();
      if (file.rfind("cell_", 0) != 0 || entry.path().extension() != ".json") continue;
      const auto j = read_json(entry.path());
      const int index = j["index"].get<int>();
      add_outcome(cells[index], j["retrain"], {});
      arch[index] = j["retrain"]["arch"].get<std::string>();
    }
  }
  if (cells.empty()) return {};
  std::size_t full = 0;
  for (const auto& [index, row] : cells) full = std::max(full, row.returns.size());
  std::ostringstream md, csv, points;
  md << "\n## Spread of random cells (the same cells for every seed)\n\n| cell | params | return "
        "(mean ± std over seeds) |"
     << metric_header(names) << " seeds | edges |\n|---|---|---|" << metric_rule(names)
     << "---|---|\n";
  csv << "cell,params,return_mean,return_std,seeds,edges\n";
  std::vector<double> means, stds;
  for (const auto& [index, row] : cells) {
    const MeanStd m = mean_std(row.returns);
    md << "| " << index << " | " << row.params.front() << " | " << format(row.returns, 1) << " |"
       << metric_cells(row, names) << " " << row.returns.size() << " | " << arch[index] << " |\n";
    csv << index << ',' << row.params.front() << ',' << m.mean << ',' << m.std << ','
        << row.returns.size() << ",\"" << arch[index] << "\"\n";
    for (double r : row.returns) points << index << ' ' << r << '\n';
    if (row.returns.size() == full) {  // only cells trained in every seed judge the spread
      means.push_back(m.mean);
      stds.push_back(m.std);
    }
  }
  const MeanStd spread = mean_std(means), seed_std = mean_std(stds);
  const double largest = stds.empty() ? 0.0 : *std::max_element(stds.begin(), stds.end());
  md << std::fixed << std::setprecision(2) << "\nSpread over the " << means.size()
     << " cells trained with all " << full << " seeds: std of the cells' mean returns **"
     << spread.std << "**; seed-to-seed std of one cell: mean " << seed_std.mean << ", largest "
     << largest << "; ratio spread / mean seed std **" << spread.std / seed_std.mean << "**.\n";
  write_text(out / "spread.csv", csv.str());
  write_text(out / "spread_points.dat", points.str());
  write_text(out / "spread.gp",
             "set terminal pngcairo size 700,450\nset output '" + (out / "spread.png").string() +
                 "'\nset xlabel 'random cell'\nset ylabel 'evaluation return (one point per "
                 "seed)'\nset xtics 1\nset offsets 0.5, 0.5, 0, 0\nplot '" +
                 (out / "spread_points.dat").string() + "' using 1:2 with points pt 7 notitle\n");
  run_gnuplot(out / "spread.gp");
  return md.str();
}

// Training return (last 100 episodes) of every method and seed.
inline void plot_learning_curves(const std::string& program,
                                 const std::vector<std::pair<std::uint64_t, fs::path>>& seeds,
                                 const fs::path& out) {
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
          "set ylabel 'training return (last 100 episodes)'\nset title '"
       << program << ": " << seeds.size() << " seed(s)'\nplot ";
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
  if (first_plot) return;  // nothing trained yet
  write_text(out / "learning_curves.gp", plot.str() + "\n");
  run_gnuplot(out / "learning_curves.gp");
}

// α's softmax weights over training, one panel per edge (seed 001 Fig. 8 left).
inline void plot_alpha(const fs::path& alpha, std::uint64_t seed, const fs::path& out) {
  std::ifstream in(alpha);
  std::string header;
  std::getline(in, header);
  std::vector<std::string> columns;
  std::stringstream stream(header);
  for (std::string item; std::getline(stream, item, ',');) columns.push_back(item);
  if (columns.size() < 2 + OpSet::size) return;  // no weights logged yet
  const std::size_t edges = (columns.size() - 2) / OpSet::size;
  const std::size_t panel_cols = std::min<std::size_t>(edges, 5);
  const std::size_t panel_rows = (edges + panel_cols - 1) / panel_cols;
  std::ostringstream a;
  a << "set terminal pngcairo size " << 300 * panel_cols << "," << 260 * panel_rows + 40
    << "\nset output '" << (out / "alpha_weights.png").string()
    << "'\nset termoption noenhanced\nset datafile separator ','\nset format x '%.1s%c'\nset "
       "xtics font ',8'\nset yrange [0:*]\nset key top left font ',7'\n"
    << "set multiplot layout " << panel_rows << "," << panel_cols
    << " title 'softmax(α) per edge c<cell>_n<node>_from<state> over env steps, seed " << seed
    << "'\n";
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
  write_text(out / "alpha_weights.gp", a.str());
  run_gnuplot(out / "alpha_weights.gp");
}

}  // namespace detail

// Tables and plots from every seed_<s> folder of `out` (`eval_episodes`: what the text says when no
// seed folder has a study.json).
inline void summarize(const std::string& program, int eval_episodes, const fs::path& out) {
  std::vector<std::pair<std::uint64_t, fs::path>> seeds;
  for (const auto& entry : fs::directory_iterator(out))
    if (entry.is_directory() && entry.path().filename().string().rfind("seed_", 0) == 0)
      seeds.push_back({std::stoull(entry.path().filename().string().substr(5)), entry.path()});
  std::sort(seeds.begin(), seeds.end());
  nasrl::core::require(!seeds.empty(), program, " --summarize: no seed_<s> folder in '",
                       out.string(), "'");
  std::map<std::string, detail::Row> rows;
  std::vector<std::string> order;
  std::set<std::string> names;
  std::vector<double> candidates, candidate_steps;
  std::string random_budget;
  const auto add = [&](const nlohmann::json& j, const nlohmann::json& search) {
    const std::string method = j["method"];
    if (!rows.count(method)) order.push_back(method);
    detail::add_outcome(rows[method], j, search);
    for (const auto& [name, value] : j["metrics"].items()) names.insert(name);
  };
  for (const auto& [seed, dir] : seeds) {
    if (fs::exists(dir / "darts.json")) {
      const auto j = read_json(dir / "darts.json");
      add(j["search"], {});
      if (j.contains("retrain")) add(j["retrain"], j["search"]);
    }
    if (fs::exists(dir / "random.json")) {
      const auto j = read_json(dir / "random.json");
      add(j["retrain"], j["search"]);
      candidates.push_back(j["candidates"].get<double>());
      candidate_steps.push_back(j["candidate_steps"].get<double>());
      random_budget = j["budget"].get<std::string>();
    }
    if (fs::exists(dir / "mlp.json")) add(read_json(dir / "mlp.json")["retrain"], {});
  }
  std::ostringstream md, csv;
  md << "| method | params | return (mean ± std over seeds) |" << detail::metric_header(names)
     << " env steps (incl. search) | wall-clock s (incl. search) | CPU s (incl. search) | seeds "
        "|\n|---|---|---|"
     << detail::metric_rule(names) << "---|---|---|---|\n";
  csv << "method,params,return_mean,return_std,env_steps,seconds,cpu_seconds,seeds\n";
  for (const auto& method : order) {
    const detail::Row& row = rows[method];
    const MeanStd r = mean_std(row.returns);
    md << "| " << method << " | " << format(row.params, 0) << " | " << format(row.returns, 1)
       << " |" << detail::metric_cells(row, names) << " " << format(row.steps, 0) << " | "
       << format_seconds(row.seconds) << " | " << format_seconds(row.cpu_seconds) << " | "
       << row.returns.size() << " |\n";
    csv << method << ',' << mean_std(row.params).mean << ',' << r.mean << ',' << r.std << ','
        << mean_std(row.steps).mean << ',' << mean_std(row.seconds).mean << ','
        << mean_std(row.cpu_seconds).mean << ',' << row.returns.size() << '\n';
  }
  if (!candidates.empty())
    md << "\nRandom search trained " << format(candidates, 1) << " candidates per seed ("
       << std::lround(candidate_steps.front()) << " env steps each) within the supernet search's "
       << (random_budget == "steps" ? "env steps" : "wall-clock") << ".\n";
  for (const auto& [seed, dir] : seeds)  // the runs' own setting, not this command's default
    if (fs::exists(dir / "study.json")) {
      eval_episodes = read_json(dir / "study.json")["eval_episodes"].get<int>();
      break;
    }
  md << "\nReturns: deterministic policy, " << eval_episodes
     << " evaluation episodes per policy (the same start states for every method and seed); the "
        "darts supernet row is the supernet itself before discretisation.\n";
  md << detail::spread_section(seeds, out, names);
  write_text(out / "table.md", md.str());
  write_text(out / "table.csv", csv.str());
  std::cout << md.str();
  detail::plot_learning_curves(program, seeds, out);
  const fs::path alpha = seeds.front().second / "alpha_weights.csv";
  if (fs::exists(alpha)) detail::plot_alpha(alpha, seeds.front().first, out);
  if (fs::exists(seeds.front().second / "cell.dot"))
    fs::copy_file(seeds.front().second / "cell.dot", out / "cell.dot",
                  fs::copy_options::overwrite_existing);
}

}  // namespace nasrl_examples::darts_study
