#pragma once
// Reading an evaluation table the way HyperPPO does (seed 000 §IV, docs/design.md §6):
// - select_thresholds: the best architecture ("max") and, for each X, the fewest-parameter
//   architecture that reaches X % of it;
// - survival_curve: how many architectures reach at least a given return (seed Fig. 5);
// - pareto_front: the architectures no smaller one beats (params vs return);
// - smallest_within: a task's own criterion, the fewest-parameter architecture whose metrics all
//   stay within limits (the quadrotor main job's export rule: hover error and crash rate).

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "nasrl/core/atomic_file.hpp"
#include "nasrl/core/error.hpp"
#include "nasrl/eval/table.hpp"

namespace nasrl::eval {

enum class Normalisation {
  // As the reference code: returns are min-max normalised over the table, n = (r - min) /
  // (max - min), and an architecture reaches X % when n >= X / 100 (the max has n = 1). If all
  // returns are equal, every architecture reaches every X.
  min_max,
  // As the paper's text ("the smallest architectures that provided 90% of the highest reward"):
  // r >= X % of the best return when that is >= 0. Quadrotor returns are negative, where "X %
  // of the best" would demand *more* than the best, so for a negative best return r_max the
  // threshold is r_max - (1 - X/100) * |r_max|: a return that is at most (100 - X) % worse.
  raw_ratio,
};

struct Selection {
  Normalisation normalisation = Normalisation::min_max;
  ArchitectureResult max;                   // highest mean return
  std::map<int, ArchitectureResult> picks;  // X -> fewest-parameter architecture reaching X %
  std::map<int, double> thresholds;         // X -> the mean return that had to be reached

  [[nodiscard]] const ArchitectureResult& at(int percent) const {
    const auto found = picks.find(percent);
    core::require(found != picks.end(), "Selection::at: no pick for ", percent,
                  " %, expected one of the percents passed to select_thresholds");
    return found->second;
  }
};

namespace detail {

inline void require_rewards(const ResultTable& table, const char* who) {
  core::require(!table.empty(), who, ": empty table, expected at least one architecture");
  for (const auto& row : table)
    core::require(std::isfinite(row.mean_return), who, ": architecture ", row.arch, " (index ",
                  row.index, ") has mean return ", row.mean_return, ", expected a finite value");
}

// Higher return first; then fewer parameters; then lower index (a total, deterministic order).
inline bool better(const ArchitectureResult& a, const ArchitectureResult& b) {
  if (a.mean_return != b.mean_return) return a.mean_return > b.mean_return;
  if (a.params != b.params) return a.params < b.params;
  return a.index < b.index;
}

// Fewer parameters first; ties -> higher return, then lower index.
inline bool smaller(const ArchitectureResult& a, const ArchitectureResult& b) {
  if (a.params != b.params) return a.params < b.params;
  if (a.mean_return != b.mean_return) return a.mean_return > b.mean_return;
  return a.index < b.index;
}

}  // namespace detail

inline Selection select_thresholds(const ResultTable& table,
                                   const std::vector<int>& percents = {90, 80, 70, 60, 50},
                                   Normalisation normalisation = Normalisation::min_max) {
  detail::require_rewards(table, "select_thresholds");
  for (int percent : percents)
    core::require(percent > 0 && percent <= 100, "select_thresholds: percent ", percent,
                  ", expected 0 < percent <= 100");
  Selection selection;
  selection.normalisation = normalisation;
  selection.max = *std::min_element(table.begin(), table.end(), detail::better);
  const double best = selection.max.mean_return;
  double worst = best;
  for (const auto& row : table) worst = std::min(worst, row.mean_return);

  for (int percent : percents) {
    const double fraction = percent / 100.0;
    double threshold = 0.0;
    if (normalisation == Normalisation::min_max)
      threshold = best == worst ? worst : worst + fraction * (best - worst);
    else  // written so that 90 % of 100 is exactly 90 and 90 % of -10 exactly -11
      threshold = best >= 0 ? best * percent / 100.0 : best * (200 - percent) / 100.0;
    const auto reaches = [&](const ArchitectureResult& row) {
      if (normalisation == Normalisation::raw_ratio) return row.mean_return >= threshold;
      if (best == worst) return true;
      return (row.mean_return - worst) / (best - worst) >= fraction;
    };
    const ArchitectureResult* pick = nullptr;
    for (const auto& row : table)
      if (reaches(row) && (pick == nullptr || detail::smaller(row, *pick))) pick = &row;
    // The max itself always reaches the threshold, so there is a pick.
    selection.picks[percent] = *pick;
    selection.thresholds[percent] = threshold;
  }
  return selection;
}

struct MetricLimit {
  std::string metric;  // a key of ArchitectureResult::metrics
  double max = 0.0;    // the row meets the limit when metric <= max
};

// Whether every limited metric of `row` is within its limit; a missing metric is an error.
inline bool within(const ArchitectureResult& row, const std::vector<MetricLimit>& limits) {
  for (const auto& limit : limits) {
    const auto found = row.metrics.find(limit.metric);
    core::require(found != row.metrics.end(), "within: architecture ", row.arch, " has no metric '",
                  limit.metric, "'");
    if (!(found->second <= limit.max)) return false;
  }
  return true;
}

// The fewest-parameter row (ties: higher return, then lower index) whose every limited metric is
// within its limit. Throws when none is, naming the row that came closest (the smallest largest
// ratio metric / max).
inline const ArchitectureResult& smallest_within(const ResultTable& table,
                                                 const std::vector<MetricLimit>& limits) {
  detail::require_rewards(table, "smallest_within");
  core::require(!limits.empty(), "smallest_within: no limits, expected >= 1");
  for (const auto& limit : limits)
    core::require(std::isfinite(limit.max) && limit.max > 0, "smallest_within: limit ", limit.max,
                  " on '", limit.metric, "', expected a finite value > 0");
  const auto worst_ratio = [&](const ArchitectureResult& row) {
    double ratio = 0.0;
    for (const auto& limit : limits) {
      const auto found = row.metrics.find(limit.metric);
      core::require(found != row.metrics.end(), "smallest_within: architecture ", row.arch,
                    " has no metric '", limit.metric, "'");
      ratio = std::max(ratio, found->second / limit.max);
    }
    return ratio;
  };
  const ArchitectureResult* pick = nullptr;
  const ArchitectureResult* closest = nullptr;
  double closest_ratio = 0.0;
  for (const auto& row : table) {
    const double ratio = worst_ratio(row);
    if (within(row, limits) && (pick == nullptr || detail::smaller(row, *pick))) pick = &row;
    if (closest == nullptr || ratio < closest_ratio) {
      closest = &row;
      closest_ratio = ratio;
    }
  }
  if (pick != nullptr) return *pick;
  std::string wanted, found;
  for (const auto& limit : limits) {
    wanted += (wanted.empty() ? "" : ", ") + limit.metric + " <= " + detail::csv_number(limit.max);
    found += (found.empty() ? "" : ", ") + limit.metric + " " +
             detail::csv_number(closest->metrics.at(limit.metric));
  }
  core::fail("smallest_within: none of ", table.size(), " architectures meets ", wanted,
             "; the closest is ", closest->arch, " (", closest->params, " params): ", found);
}

struct SurvivalPoint {
  double reward = 0.0;            // x
  std::size_t architectures = 0;  // how many architectures have mean return >= x
};

// num_points values of x evenly spaced from the lowest to the highest mean return (both
// included), each with the number of architectures reaching it: seed Fig. 5.
inline std::vector<SurvivalPoint> survival_curve(const ResultTable& table,
                                                 std::size_t num_points = 100) {
  detail::require_rewards(table, "survival_curve");
  core::require(num_points >= 2, "survival_curve: num_points ", num_points, ", expected >= 2");
  std::vector<double> rewards;
  rewards.reserve(table.size());
  for (const auto& row : table) rewards.push_back(row.mean_return);
  std::sort(rewards.begin(), rewards.end());
  const double low = rewards.front();
  const double high = rewards.back();
  std::vector<SurvivalPoint> curve(num_points);
  for (std::size_t k = 0; k < num_points; ++k) {
    const double x = k + 1 == num_points ? high
                                         : low + (high - low) * static_cast<double>(k) /
                                                     static_cast<double>(num_points - 1);
    const auto first = std::lower_bound(rewards.begin(), rewards.end(), x);
    curve[k] = {x, static_cast<std::size_t>(rewards.end() - first)};
  }
  return curve;
}

// The rows, by parameters ascending, whose return is strictly higher than that of every row with
// fewer (or as many) parameters before them: what the smallest network reaching each level is.
inline ResultTable pareto_front(const ResultTable& table) {
  detail::require_rewards(table, "pareto_front");
  ResultTable sorted = table;
  std::sort(sorted.begin(), sorted.end(), detail::smaller);
  ResultTable front;
  for (const auto& row : sorted)
    if (front.empty() || row.mean_return > front.back().mean_return) front.push_back(row);
  return front;
}

// Columns: reward, architectures.
inline void write_csv(const std::vector<SurvivalPoint>& curve, const std::filesystem::path& path) {
  std::string text = "reward,architectures\n";
  for (const auto& point : curve)
    text += detail::csv_number(point.reward) + "," + std::to_string(point.architectures) + "\n";
  core::write_file_atomically(path, text, "write_csv");
}

}  // namespace nasrl::eval
