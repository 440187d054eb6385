// One seed of the main job: HyperPPO over the search space, the staged evaluation of every
// architecture, the paper's picks and the export rule, fine-tuning, the Table I baselines, the
// exported header and results.json.

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <optional>
#include <type_traits>

#include "../common/output_files.hpp"
#include "../common/quad_robustness.hpp"
#include "../common/stop_on_signal.hpp"
#include "nasrl/arch/search_space.hpp"
#include "nasrl/deploy/c_header.hpp"
#include "nasrl/deploy/policy_file.hpp"
#include "nasrl/deploy/policy_files.hpp"
#include "nasrl/env/bullet/quadrotor_error_integral.hpp"
#include "nasrl/eval/distributed.hpp"
#include "nasrl/eval/evaluate.hpp"
#include "nasrl/eval/staged.hpp"
#include "nasrl/eval/task_metrics.hpp"
#include "nasrl/pipeline/export_decision.hpp"
#include "nasrl/pipeline/journal.hpp"
#include "nasrl/pipeline/policy_store.hpp"
#include "nasrl/pipeline/record_json.hpp"
#include "nasrl/pipeline/seed_streams.hpp"
#include "nasrl/pipeline/table_one.hpp"
#include "nasrl/pipeline/training.hpp"
#include "nasrl/rl/config_json.hpp"
#include "tuning.hpp"

namespace hyperppo_quadrotor {

using namespace nasrl;

namespace {

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

void print_row(const std::string& name, const eval::ArchitectureResult& row) {
  std::printf("%-28s %-16s %8ld %12.2f %12.3f %8.1f %5d\n", name.c_str(), row.arch.c_str(),
              static_cast<long>(row.params), row.mean_return, row.metrics.at("distance_last_5s"),
              100.0 * row.metrics.at("crash"), row.episodes);
}

void print_header() {
  std::printf("\n%-28s %-16s %8s %12s %12s %8s %5s\n", "pick", "architecture", "params",
              "mean return", "dist 5s [m]", "crash %", "eps");
}

long count_if(const eval::ResultTable& table, const auto& predicate) {
  return static_cast<long>(std::count_if(table.begin(), table.end(), predicate));
}

// What the journal's entries belong to: the trained GHN (its parameters) and what judges it.
std::string journal_context(const Search& trainer, const Options& options) {
  return pipeline::trained_model_context(trainer) + " judged " + options.judged_scenario() +
         " goal_shift " + std::to_string(options.goal_shift) + " eval_envs " +
         std::to_string(options.eval_envs);
}

}  // namespace

nlohmann::json run_search(const Options& options, rl::PpoConfig config, const fs::path& out,
                          core::Communicator& comm) {
  const bool root = comm.is_root();
  if (root) fs::create_directories(out);
  config.csv_log = (out / "train.csv").string();
  config.checkpoint = (out / "checkpoint.ckpt").string();
  if (root) rl::save_config(config, out / "config.json");
  // Judged on --judge-scenario where given (e.g. each scenario of a run trained on the mix).
  const auto quad = quad_config(options.judged_scenario());
  const auto space = options.search_space();
  if (root)
    std::cerr << "hyperppo_quadrotor: seed " << config.seed << ", " << space.size()
              << " architectures, scenario " << options.scenario << " (judged on "
              << options.judged_scenario() << "), " << options.steps << " env steps, "
              << comm.size() << " rank(s)" << (options.randomize ? ", randomised airframes" : "")
              << "\n";
  const auto wall_start = std::chrono::steady_clock::now();
  const auto stream = [&](pipeline::Stream name) {
    return pipeline::stream_seed(config.seed, name);
  };
  const env::bullet::QuadrotorConfig train_quad =
      train_quad_config(options, quad_config(options.scenario));
  env::VecEnv<Quad> envs(config.num_envs, core::rank_seed(config.seed, comm.rank()),
                         config.env_threads, train_quad);
  Search trainer(config, space, envs, core::Rng{config.seed});
  if (comm.size() > 1) trainer.distribute(comm);
  const bool resumed = !options.resume.empty();
  if (resumed) {
    trainer.load_checkpoint(options.resume);
    if (root) std::cerr << "resumed at iteration " << trainer.iteration() << "\n";
  }

  if (!options.export_arch.empty()) {  // the seed's "one inference step" for any architecture
    const auto policy = trainer.ghn().estimate(arch::Architecture::parse(options.export_arch));
    if (!root) return {};
    const auto files = deploy::export_policy_files(policy, trainer.obs_norm(), out, "quad_policy");
    std::printf("exported the GHN estimate of %s at %ld env steps to %s: %zu bytes of flash\n",
                options.export_arch.c_str(), trainer.env_steps(), (out / "policy.h").c_str(),
                files.float_header.flash_bytes);
    return {};
  }

  // Learning curve: a fixed probe set spread over the space (by parameter count).
  env::VecEnv<Quad> eval_envs(options.eval_envs, stream(pipeline::Stream::evaluation_envs),
                              config.env_threads, quad);
  const std::vector<std::size_t> probe =
      options.probe_archs > 0 ? pipeline::spread_indices(space.size(), options.probe_archs)
                              : std::vector<std::size_t>{};
  if (!options.evaluate_only) {
    const nasrl_examples::StopOnSignal stop(comm.size() == 1);
    pipeline::TrainingPlan plan{options.steps,
                                probe,
                                options.probe_every,
                                out / "curve.csv",
                                stream(pipeline::Stream::probe),
                                resumed,
                                options.keep_checkpoints,
                                [&] { return stop.requested(); }};
    pipeline::train_search(trainer, plan, eval_envs, comm);
    stop.finish(trainer, "hyperppo_quadrotor");
  }
  const double train_seconds = seconds_since(wall_start);

  // Staged evaluation: all architectures, then the best of each size class on fresh episodes.
  eval::StagedOptions staged;
  staged.stages = {{options.eval_episodes, 0}};
  for (std::size_t k = 0; k < options.stage_episodes.size(); ++k)
    staged.stages.push_back(
        {options.stage_episodes[k], static_cast<std::size_t>(options.stage_keep[k])});
  staged.classes_per_octave = options.classes_per_octave;
  staged.seed = stream(pipeline::Stream::stages);
  // The architectures are judged on the judged env (with_judged_env): eval_envs, which the probe
  // curve above also flies, or the goal-shift twin of it.
  std::optional<env::VecEnv<ShiftedQuad>> shifted_envs;
  if (!std::is_same_v<Quad, ShiftedQuad> && options.goal_shift)
    shifted_envs.emplace(options.eval_envs, stream(pipeline::Stream::evaluation_envs),
                         config.env_threads, quad);
  const auto evaluate_subset = [&](const std::vector<std::size_t>& indices, int episodes,
                                   std::uint64_t seed) {
    if (root)
      std::fprintf(stderr, "evaluating %zu architectures on %d episodes each\n", indices.size(),
                   episodes);
    eval::EvalOptions stage_options;
    stage_options.episodes = episodes;
    stage_options.seed = seed;
    const auto estimate = [&](std::size_t k) {
      return trainer.ghn().estimate(space.at(indices[k]));
    };
    return with_judged_env(options.goal_shift, [&]<class E>() {
      auto& envs = [&]() -> env::VecEnv<E>& {
        if constexpr (std::is_same_v<E, Quad>)
          return eval_envs;
        else
          return *shifted_envs;
      }();
      return eval::evaluate_all(comm, estimate, indices.size(), envs, trainer.obs_norm(),
                                stage_options,
                                nasrl::eval::hover_metrics_of<nasrl::env::bullet::Quadrotor>);
    });
  };
  // A search killed after training resumes its evaluation and fine-tuning from out/journal.
  pipeline::Journal journal(out / "journal", journal_context(trainer, options), root);
  const eval::SubsetEvaluator evaluate = journal.journaled(evaluate_subset);
  const auto eval_start = std::chrono::steady_clock::now();
  const eval::StagedResult evaluation = eval::staged_evaluation(evaluate, space.size(), staged);
  const double eval_seconds = seconds_since(eval_start);
  // Named architectures (--judge-archs), as the GHN estimates them, on the finalists' episodes
  // (the last stage's start states); every rank takes part, as in the stages.
  eval::EvalOptions last_stage;
  last_stage.episodes = staged.stages.back().episodes;
  last_stage.seed = eval::stage_seed(staged.seed, staged.stages.size() - 1);
  std::vector<std::size_t> named;
  for (const auto& text : options.judge_archs)
    named.push_back(space.index_of(arch::Architecture::parse(text)));
  const eval::ResultTable named_rows =
      named.empty() ? eval::ResultTable{} : evaluate(named, last_stage.episodes, last_stage.seed);
  if (!root) return {};  // rank 0 alone fine-tunes, exports and writes the results
  const eval::ResultTable& finalists = evaluation.finalists();
  eval::write_csv(evaluation.latest, out / "architectures.csv");
  eval::write_csv(finalists, out / "finalists.csv");
  eval::write_csv(eval::survival_curve(evaluation.latest, 200), out / "survival.csv");
  eval::write_csv(eval::pareto_front(evaluation.latest), out / "pareto.csv");

  // The paper's picks, among the finalists (each judged on the last stage's episodes).
  const std::vector<int> percents{90, 80, 70, 60, 50};
  const auto picks = eval::select_thresholds(finalists, percents);
  const auto raw_picks =
      eval::select_thresholds(finalists, percents, eval::Normalisation::raw_ratio);
  print_header();
  print_row("max", picks.max);
  for (int p : percents) print_row(std::to_string(p) + " % (min-max)", picks.at(p));
  print_row("80 % (raw ratio)", raw_picks.at(80));
  // The non-learned reference on the finalists' episodes.
  const eval::ArchitectureResult scripted =
      scripted_reference(quad, last_stage, options.eval_envs, config.env_threads);
  print_row("scripted HoverController", scripted);
  for (const auto& row : named_rows) print_row("judged " + row.arch, row);

  // Robustness: a policy on randomised airframes (the same ones for every policy of this seed).
  nasrl_examples::AirframeJudging judging{options.airframes, options.airframe_episodes,
                                          stream(pipeline::Stream::airframes), config.env_threads};
  if (options.robust_distance > 0) judging.distance_limit = options.robust_distance;
  judging.crash_limit = options.max_crash_rate;
  const auto on_airframes = [&](const Policy& policy, const ObsNorm& norm,
                                const std::string& label) {
    return with_judged_env(options.goal_shift, [&]<class E>() {
      const bool shifted = std::is_same_v<E, ShiftedQuad> && options.goal_shift;
      return nasrl_examples::judge_on_airframes<E>(policy, norm, quad, judging,
                                                   label + (shifted ? " (goal shift)" : ""));
    });
  };
  const auto robust = [&](const nlohmann::json& judged) {
    return judged["flown"]["airframes"].get<int>() == options.airframes;
  };

  nlohmann::json results{
      {"format", 2},
      {"scenario", options.scenario},
      {"judged_scenario", options.judged_scenario()},
      {"goal_shift",
       options.goal_shift || std::is_same_v<Quad, env::bullet::QuadrotorWithGoalShift>},
      {"env_steps", trainer.env_steps()},
      {"train_seconds", train_seconds},
      {"eval_seconds", eval_seconds},
      {"architectures", space.size()},
      {"space_widths", options.space_widths},
      {"space_depths", options.space_depths},
      {"seed", config.seed},
      {"std_mode", rl::to_string(config.std_mode)},
      {"ranks", comm.size()},
      {"ghn_decoder_features", trainer.ghn().config.decoder_features},
      {"ghn_params", core::num_params(trainer.ghn())},
      {"scripted", pipeline::row_json(scripted)}};
  pipeline::add_picks(results, picks, raw_picks);
  pipeline::add_stages(results, staged, evaluation);
  for (const auto& row : named_rows) results["judged_archs"][row.arch] = pipeline::row_json(row);
  const auto small = [](const eval::ArchitectureResult& row) { return row.params <= 300; };
  const auto hovering = [&](const eval::ArchitectureResult& row) { return hovers(row, options); };
  results["counts"] = {
      {"hovering_finalists", count_if(finalists, hovering)},
      {"finalists", finalists.size()},
      {"hovering_small_finalists",
       count_if(finalists, [&](const auto& row) { return small(row) && hovering(row); })},
      {"hovering_first_stage", count_if(evaluation.stages[0], hovering)},
      {"hovering_small_first_stage", count_if(evaluation.stages[0], [&](const auto& row) {
         return small(row) && hovering(row);
       })}};

  // The export rule on the GHN's estimates (robust ones with --robust-distance), then on
  // fine-tuned candidates (--finetune-steps), with the nominal picks as the robust fallback.
  TuningJob job{config,
                train_quad,
                quad,
                options.eval_envs,
                staged.stages.back().episodes,
                stream(pipeline::Stream::tuning_confirmation),
                options.goal_shift,
                {},
                options.finetune_log_std == "search" ? rl::StartingLogStd::search
                                                     : rl::StartingLogStd::initial};
  const pipeline::ExportRule rule{hover_limits(options), options.robust_distance > 0};
  const pipeline::FinetunePlan plan{options.finetune_steps, options.finetune_candidates,
                                    options.finetune_archs, options.classes_per_octave};
  pipeline::ExportTask<Flyable> task;
  task.estimate = [&](const arch::Architecture& arch) {
    return Flyable{trainer.ghn().estimate(arch), trainer.obs_norm()};
  };
  task.finetune = journal.journaled<Flyable>(
      [&](const arch::Architecture& arch) {
        job.csv_log = out / ("finetune_" + arch.to_string() + ".csv");
        return finetune(job, trainer, arch, options.finetune_steps);
      },
      // Everything fine-tuning depends on besides the GHN: a journaled candidate is reused only
      // for the same.
      "steps " + std::to_string(options.finetune_steps) + " log_std " + options.finetune_log_std +
          " scenario " + options.scenario + " randomize " + std::to_string(options.randomize) +
          " episode_seconds " + std::to_string(options.train_episode_seconds) + " episodes " +
          std::to_string(job.episodes) + " seed " + std::to_string(job.eval_seed) + " config " +
          rl::to_json(config).dump(),
      pipeline::policy_file_store<Flyable>());
  task.robustness = [&](const Flyable& candidate, const std::string& label) {
    const nlohmann::json judged = on_airframes(candidate.policy, candidate.obs_norm, label);
    return pipeline::RobustVerdict{robust(judged),
                                   judged["worst"]["distance_last_5s"].get<double>()};
  };
  task.report_row = print_row;
  task.report_note = [](const std::string& note) { std::printf("%s\n", note.c_str()); };
  auto decision = pipeline::decide_export(evaluation, picks, rule, plan, task);
  job.csv_log.clear();
  pipeline::add_decision(results, decision);
  const std::string& export_arch = decision.arch;
  const std::string& source = decision.source;
  const Policy& exported_policy = decision.exported->policy;
  const ObsNorm& exported_norm = decision.exported->obs_norm;

  // Judged again on episodes that chose nothing: the rule picked on the finalists' last-stage
  // episodes, or stopped at the first fine-tuned candidate that passed on the tuning episodes.
  TuningJob judge = job;
  judge.eval_seed = stream(pipeline::Stream::confirmation);
  const eval::ArchitectureResult exported = confirm(judge, exported_policy, exported_norm);
  print_row("exported (" + source + ")", exported);
  results["export"] = pipeline::row_json(exported);
  results["export"]["source"] = source;
  results["export"]["rule_met"] = hovers(exported, options);
  if (options.airframes > 0) {
    // Nominal (the rows above) against randomised airframes, for the exported policy and the
    // paper's max and 80 % picks.
    results["export"]["airframes"] =
        on_airframes(exported_policy, exported_norm, "exported " + export_arch);
    if (rule.require_robust)
      results["export"]["rule_met"] =
          hovers(exported, options) && robust(results["export"]["airframes"]);
    for (const auto& [name, row] :
         {std::pair<std::string, const eval::ArchitectureResult&>{"max", picks.max},
          {"80", picks.at(80)}})
      results["airframes"][name] =
          on_airframes(trainer.ghn().estimate(arch::Architecture::parse(row.arch)),
                       trainer.obs_norm(), "GHN estimate, " + name + " pick " + row.arch);
  }
  results["randomize"] = options.randomize;

  // The seed's Table I for the exported architecture, all on the same confirmation episodes.
  if (options.baseline) {
    pipeline::TableOneTask<Flyable> table_task;
    table_task.estimate = [&](const arch::Architecture& arch) {
      return Flyable{trainer.ghn().estimate(arch), trainer.obs_norm()};
    };
    table_task.judge = [&](const Flyable& flyable) {
      return confirm(job, flyable.policy, flyable.obs_norm);
    };
    table_task.finetune = [&](const arch::Architecture& arch, long steps) {
      return finetune(job, trainer, arch, steps);
    };
    table_task.from_scratch = [&](const arch::Architecture& arch, long steps) {
      return from_scratch(job, arch, steps);
    };
    table_task.report_row = print_row;
    std::optional<Tuned> tuned;
    if (decision.export_tuned) tuned = std::move(*decision.tuned);
    pipeline::add_table_one(results, pipeline::table_one(arch::Architecture::parse(export_arch),
                                                         {trainer.env_steps(), train_seconds,
                                                          options.finetune_steps, false},
                                                         table_task, std::move(tuned)));
  }
  if (!options.baseline_hidden.empty()) {
    const arch::Architecture widths{
        std::vector<Index>(options.baseline_hidden.begin(), options.baseline_hidden.end())};
    const Tuned ppo = from_scratch(job, widths, trainer.env_steps() + options.finetune_steps);
    print_row("ppo " + widths.to_string(), ppo.row);
    results["baseline"] = pipeline::row_json(ppo.row);
    results["baseline"]["train_seconds"] = ppo.train_seconds;
  }

  // The trajectory starts where the exported policy's first judging episode starts.
  record_trajectory(exported_policy, exported_norm, quad, options.goal_shift,
                    eval::episode_seed(judge.eval_seed, 0), out / "trajectory.csv");
  // The exported policy three ways: the C header in float and in int8 (scripts/firmware_size
  // compiles them for the Crazyflie's Cortex-M4F), and a policy file to export or fly it again.
  const auto [report, int8_report] =
      deploy::export_policy_files(exported_policy, exported_norm, out, "quad_policy");
  // The best finalist as the GHN estimates it, to fly or export it again (export_policy).
  deploy::save_policy(out / "policy_max.ckpt",
                      trainer.ghn().estimate(arch::Architecture::parse(picks.max.arch)),
                      trainer.obs_norm());
  results["export"]["flash_bytes"] = report.flash_bytes;
  results["export"]["int8_flash_bytes"] = int8_report.flash_bytes;
  results["export"]["normaliser_bytes"] = report.normaliser_bytes;
  results["export"]["stack_bytes"] = report.stack_bytes;
  std::printf(
      "\nexported %s (%s, %s): %zu bytes of flash (int8 in policy_int8.h: %zu), %zu bytes of "
      "stack\n",
      (out / "policy.h").c_str(), export_arch.c_str(), source.c_str(), report.flash_bytes,
      int8_report.flash_bytes, report.stack_bytes);
  char title[160];
  std::snprintf(title, sizeof title, "%s (%ld params, %s): %.3f m over the last 5 s",
                exported.arch.c_str(), static_cast<long>(exported.params), source.c_str(),
                exported.metrics.at("distance_last_5s"));
  plot_all(out, !probe.empty(), title, options.hover_distance);
  nasrl_examples::write_text(out / "results.json", results.dump(2) + "\n");
  std::printf("results in %s\n", out.c_str());
  return results;
}

}  // namespace hyperppo_quadrotor
