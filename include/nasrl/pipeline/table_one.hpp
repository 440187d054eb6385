#pragma once
// The seed's Table I for one architecture: the GHN's estimate, the estimate fine-tuned for f env
// steps, and PPO from scratch for f steps, for the search's steps + f (and optionally for the
// search's steps), every row judged on the same episodes. As with ExportTask, the environment, its
// metrics and its training runs are the driver's callbacks; this decides which rows there are and
// in which order they are made.

#include <functional>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "nasrl/arch/architecture.hpp"
#include "nasrl/core/error.hpp"
#include "nasrl/eval/table.hpp"
#include "nasrl/pipeline/export_decision.hpp"

namespace nasrl::pipeline {

template <class Candidate>
struct TableOneTask {
  std::function<Candidate(const arch::Architecture&)> estimate;
  // The table's episodes: judges the estimate. finetune and from_scratch return their rows
  // themselves and must judge them on the same episodes (e.g. by calling the same judge).
  std::function<eval::ArchitectureResult(const Candidate&)> judge;
  // PPO on the architecture for `steps` env steps, from the GHN's estimate or from scratch.
  std::function<Trained<Candidate>(const arch::Architecture&, long steps)> finetune;
  std::function<Trained<Candidate>(const arch::Architecture&, long steps)> from_scratch;
  // Called with each row as soon as it is made (progress output); optional.
  std::function<void(const std::string& name, const eval::ArchitectureResult&)> report_row;
};

// What the table compares: the search behind the estimate, the fine-tuning steps f, and whether
// the estimate also gets its equal-steps peer when f > 0 (PPO from scratch for the search's steps
// alone; with f = 0 the last row is that run).
struct TableOnePlan {
  long search_steps = 0;
  double search_seconds = 0.0;
  long finetune_steps = 0;
  bool scratch_at_search_steps = false;
};

struct TableOneRow {
  // ghn_estimate, ppo_scratch_search_steps, ghn_finetuned, ppo_scratch_finetune_steps or
  // ppo_scratch_all_steps
  std::string name;
  eval::ArchitectureResult row;
  double train_seconds = 0.0;  // the search's for the estimate, the PPO run's otherwise
};

struct TableOne {
  std::string arch;
  long search_steps = 0;
  long finetune_steps = 0;
  std::vector<TableOneRow> rows;
};

// Rows in this order: ghn_estimate; with finetune_steps > 0, ppo_scratch_search_steps (if the
// plan asks), ghn_finetuned (`tuned` when the caller has already fine-tuned this architecture for
// finetune_steps, e.g. the export decision's candidate, else task.finetune) and
// ppo_scratch_finetune_steps; then ppo_scratch_all_steps, PPO from scratch for search_steps +
// finetune_steps: the env steps behind the fine-tuned estimate.
template <class Candidate>
TableOne table_one(const arch::Architecture& arch, const TableOnePlan& plan,
                   const TableOneTask<Candidate>& task,
                   std::optional<Trained<std::type_identity_t<Candidate>>> tuned = std::nullopt) {
  const long search_steps = plan.search_steps;
  const long finetune_steps = plan.finetune_steps;
  core::require(search_steps > 0, "pipeline::table_one: search_steps = ", search_steps,
                ", expected > 0");
  core::require(finetune_steps >= 0, "pipeline::table_one: finetune_steps = ", finetune_steps,
                ", expected >= 0");
  core::require(!tuned || finetune_steps > 0,
                "pipeline::table_one: a fine-tuned candidate given with finetune_steps = 0, "
                "expected the fine-tuning steps it was trained for");
  core::require(task.estimate && task.judge && task.from_scratch &&
                    (finetune_steps == 0 || tuned || task.finetune),
                "pipeline::table_one: the task lacks a callback it needs (estimate, judge, "
                "from_scratch, and finetune when finetune_steps > 0)");
  TableOne table{arch.to_string(), search_steps, finetune_steps, {}};
  const auto add = [&](std::string name, eval::ArchitectureResult row, double seconds) {
    if (task.report_row) task.report_row(name, row);
    table.rows.push_back({std::move(name), std::move(row), seconds});
  };
  add("ghn_estimate", task.judge(task.estimate(arch)), plan.search_seconds);
  if (finetune_steps > 0) {
    if (plan.scratch_at_search_steps) {
      const Trained<Candidate> scratch = task.from_scratch(arch, search_steps);
      add("ppo_scratch_search_steps", scratch.row, scratch.train_seconds);
    }
    const Trained<Candidate> with_f =
        tuned ? std::move(*tuned) : task.finetune(arch, finetune_steps);
    add("ghn_finetuned", with_f.row, with_f.train_seconds);
    const Trained<Candidate> scratch_f = task.from_scratch(arch, finetune_steps);
    add("ppo_scratch_finetune_steps", scratch_f.row, scratch_f.train_seconds);
  }
  const Trained<Candidate> scratch = task.from_scratch(arch, search_steps + finetune_steps);
  add("ppo_scratch_all_steps", scratch.row, scratch.train_seconds);
  return table;
}

}  // namespace nasrl::pipeline
