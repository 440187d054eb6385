#pragma once
// Staged evaluation (successive halving per size class): every architecture on a few episodes,
// the best of each size class on more fresh episodes, and so on, so that the finalists — from
// which a search's picks are made — are each judged on many episodes while the whole space costs
// little more than its first stage. Two episodes per architecture flatter small policies: with
// 2800 candidates some small one is always lucky, and only fresh episodes expose it.
//
// Size classes are bins of log2(parameters), `classes_per_octave` bins per doubling, so that the
// small architectures keep their own finalists instead of competing with the large ones.
// Each stage draws its episodes' start states from its own seed (fresh episodes, never reused).
// The evaluator is a function, so the same code runs a GHN's estimates across MPI ranks (pass a
// distributed evaluate_all; every rank then promotes the same rows) or a synthetic table.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <map>
#include <vector>

#include "nasrl/core/error.hpp"
#include "nasrl/core/rng.hpp"
#include "nasrl/eval/table.hpp"

namespace nasrl::eval {

struct Stage {
  int episodes = 2;      // fresh episodes per architecture in this stage
  std::size_t keep = 0;  // architectures per size class promoted into it (0: all; stage 0 only)
};

struct StagedOptions {
  std::vector<Stage> stages = {{4, 0}, {20, 8}, {100, 3}};
  double classes_per_octave = 2.0;
  std::uint64_t seed = 0;
  // Ranks rows within a size class, higher is better; empty: the mean return.
  std::function<double(const ArchitectureResult&)> score;
};

struct StagedResult {
  std::vector<ResultTable> stages;  // the rows of each stage, in index order
  ResultTable latest;               // every architecture's row from the last stage it reached
  [[nodiscard]] const ResultTable& finalists() const { return stages.back(); }
};

// Rows for the architectures `indices` (in that order), each on `episodes` episodes whose start
// states derive from `seed`.
using SubsetEvaluator = std::function<ResultTable(const std::vector<std::size_t>& indices,
                                                  int episodes, std::uint64_t seed)>;

inline int size_class(Index params, double classes_per_octave) {
  core::require(params >= 1, "size_class: params ", params, ", expected >= 1");
  return static_cast<int>(std::floor(std::log2(static_cast<double>(params)) * classes_per_octave));
}

inline std::uint64_t stage_seed(std::uint64_t seed, std::size_t stage) {
  return core::Rng(seed).split(static_cast<std::uint64_t>(stage)).next_u64();
}

namespace detail {

inline void validate_stages(const StagedOptions& options, std::size_t count) {
  core::require(count >= 1, "staged_evaluation: count 0, expected >= 1 architecture");
  core::require(!options.stages.empty(), "staged_evaluation: no stages, expected >= 1");
  core::require(std::isfinite(options.classes_per_octave) && options.classes_per_octave > 0,
                "staged_evaluation: classes_per_octave ", options.classes_per_octave,
                ", expected > 0");
  for (std::size_t s = 0; s < options.stages.size(); ++s) {
    const Stage& stage = options.stages[s];
    core::require(stage.episodes >= 1, "staged_evaluation: stage ", s, " has episodes ",
                  stage.episodes, ", expected >= 1");
    core::require(s == 0 || stage.keep >= 1, "staged_evaluation: stage ", s, " keeps ", stage.keep,
                  " per size class, expected >= 1 (only stage 0 evaluates all)");
    if (s > 0 && options.stages[s - 1].keep > 0)  // the message reads stages[s - 1]: not at s = 0
      core::require(stage.keep <= options.stages[s - 1].keep, "staged_evaluation: stage ", s,
                    " keeps ", stage.keep, " per size class, more than stage ", s - 1, "'s ",
                    options.stages[s - 1].keep);
  }
}

// The `keep` best rows of each size class (score, then fewer parameters, then lower index), as
// their indices in ascending order.
inline std::vector<std::size_t> promote(const ResultTable& rows, const StagedOptions& options,
                                        std::size_t keep) {
  const auto score = [&](const ArchitectureResult& row) {
    return options.score ? options.score(row) : row.mean_return;
  };
  std::map<int, std::vector<const ArchitectureResult*>> classes;
  for (const auto& row : rows)
    classes[size_class(row.params, options.classes_per_octave)].push_back(&row);
  std::vector<std::size_t> promoted;
  for (auto& [size, members] : classes) {
    std::sort(members.begin(), members.end(), [&](const auto* a, const auto* b) {
      const double sa = score(*a), sb = score(*b);
      if (sa != sb) return sa > sb;
      if (a->params != b->params) return a->params < b->params;
      return a->index < b->index;
    });
    for (std::size_t k = 0; k < std::min(keep, members.size()); ++k)
      promoted.push_back(members[k]->index);
  }
  std::sort(promoted.begin(), promoted.end());
  return promoted;
}

}  // namespace detail

inline StagedResult staged_evaluation(const SubsetEvaluator& evaluate, std::size_t count,
                                      const StagedOptions& options) {
  detail::validate_stages(options, count);
  StagedResult result;
  std::vector<std::size_t> indices(count);
  for (std::size_t i = 0; i < count; ++i) indices[i] = i;
  for (std::size_t s = 0; s < options.stages.size(); ++s) {
    const Stage& stage = options.stages[s];
    if (s > 0) indices = detail::promote(result.stages.back(), options, stage.keep);
    ResultTable rows = evaluate(indices, stage.episodes, stage_seed(options.seed, s));
    core::require(rows.size() == indices.size(), "staged_evaluation: stage ", s,
                  " evaluator returned ", rows.size(), " rows for ", indices.size(),
                  " architectures");
    for (std::size_t k = 0; k < rows.size(); ++k) rows[k].index = indices[k];
    if (s == 0) result.latest = rows;
    for (const auto& row : rows) result.latest[row.index] = row;
    result.stages.push_back(std::move(rows));
  }
  return result;
}

}  // namespace nasrl::eval
