#pragma once
// The JSON form of a search's record (nlohmann-json; include this header only where JSON is
// wanted): the schema of results.json that every HyperPPO driver writes and that the seed tables
// and plots read (docs/guide/results_json.md).

#include <nlohmann/json.hpp>

#include <string>

#include "nasrl/eval/selection.hpp"
#include "nasrl/eval/staged.hpp"
#include "nasrl/eval/table.hpp"
#include "nasrl/pipeline/export_decision.hpp"
#include "nasrl/pipeline/table_one.hpp"

namespace nasrl::pipeline {

// arch, params, mean_return, std_return, episodes, and every metric under its own name.
inline nlohmann::json row_json(const eval::ArchitectureResult& row) {
  nlohmann::json json{{"arch", row.arch},
                      {"params", row.params},
                      {"mean_return", row.mean_return},
                      {"std_return", row.std_return},
                      {"episodes", row.episodes}};
  for (const auto& [name, value] : row.metrics) json[name] = value;
  return json;
}

// max, min_max and raw_ratio: the seed's picks, each percent a key ("90", "80", ...).
inline void add_picks(nlohmann::json& record, const eval::Selection& min_max,
                      const eval::Selection& raw_ratio) {
  record["max"] = row_json(min_max.max);
  for (const auto& [percent, row] : min_max.picks)
    record["min_max"][std::to_string(percent)] = row_json(row);
  for (const auto& [percent, row] : raw_ratio.picks)
    record["raw_ratio"][std::to_string(percent)] = row_json(row);
}

// stages: each stage's episodes, promotion count and how many architectures it judged.
inline void add_stages(nlohmann::json& record, const eval::StagedOptions& options,
                       const eval::StagedResult& evaluation) {
  for (std::size_t s = 0; s < options.stages.size(); ++s)
    record["stages"].push_back({{"episodes", options.stages[s].episodes},
                                {"keep_per_class", options.stages[s].keep},
                                {"architectures", evaluation.stages[s].size()}});
}

// export_rule (ghn or ghn_error; ghn_robust when the rule required robustness; robust_fallback)
// and finetuned (every candidate tried, in order).
template <class Candidate>
void add_decision(nlohmann::json& record, const ExportDecision<Candidate>& decision) {
  if (decision.nominal_pick)
    record["export_rule"]["ghn"] = row_json(*decision.nominal_pick);
  else
    record["export_rule"]["ghn_error"] = decision.ghn_error;
  if (decision.robustness_checked)
    record["export_rule"]["ghn_robust"] =
        decision.robust_pick ? row_json(*decision.robust_pick) : nlohmann::json("none");
  for (const auto& row : decision.finetuned) record["finetuned"].push_back(row_json(row));
  if (decision.robust_fallback) record["export_rule"]["robust_fallback"] = true;
}

// table_1: each row under its name, with its train_seconds; finetune_steps and search_steps.
inline void add_table_one(nlohmann::json& record, const TableOne& table) {
  nlohmann::json json;
  for (const auto& row : table.rows) {
    json[row.name] = row_json(row.row);
    json[row.name]["train_seconds"] = row.train_seconds;
  }
  json["finetune_steps"] = table.finetune_steps;
  json["search_steps"] = table.search_steps;
  record["table_1"] = json;
}

}  // namespace nasrl::pipeline
