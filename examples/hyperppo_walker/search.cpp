// hyperppo_walker's search: HyperPPO training with the probe curve, the staged evaluation of the
// space, the picks, the export rule (optionally after fine-tuning), the seed's Table I and the
// result files.

#include <nlohmann/json.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include "../common/output_files.hpp"
#include "../common/stop_on_signal.hpp"
#include "../common/walker_common.hpp"
#include "nasrl/arch/search_space.hpp"
#include "nasrl/deploy/policy_files.hpp"
#include "nasrl/eval/distributed.hpp"
#include "nasrl/eval/evaluate.hpp"
#include "nasrl/eval/selection.hpp"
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

namespace hyperppo_walker {

namespace fs = std::filesystem;
using namespace nasrl;
using env::bullet::Walker;

namespace {

void plot_results(const fs::path& out, bool have_probe_curve) {
  const std::string dir = out.string();
  if (have_probe_curve) {
    nasrl_examples::write_text(
        out / "probe_curve.gp",
        "set terminal pngcairo size 700,450\nset output '" + dir +
            "/probe_curve.png'\nset datafile separator ','\nset xlabel 'env steps'\nset ylabel "
            "'mean return (probe set)'\nset key bottom right\nplot '" +
            dir +
            "/curve.csv' every ::1 using 1:2 with lines title 'max', '' every ::1 using 1:4 "
            "with lines title '90 %', '' every ::1 using 1:6 with lines title '80 %'\n");
    nasrl_examples::run_gnuplot(out / "probe_curve.gp");
  }
  nasrl_examples::write_text(out / "survival.gp",
                             "set terminal pngcairo size 700,450\nset output '" + dir +
                                 "/survival.png'\nset datafile separator ','\nset xlabel 'mean "
                                 "return x'\nset ylabel 'architectures with return >= x'\nplot '" +
                                 dir +
                                 "/survival.csv' every ::1 using 1:2 with lines lw 2 notitle\n");
  nasrl_examples::run_gnuplot(out / "survival.gp");
  nasrl_examples::write_text(
      out / "pareto.gp",
      "set terminal pngcairo size 700,450\nset output '" + dir +
          "/pareto.png'\nset datafile separator ','\nset logscale x\nset xlabel 'parameters'\nset "
          "ylabel 'mean return'\nplot '" +
          dir +
          "/architectures.csv' every ::1 using 3:4 with points pt 7 ps 0.4 title "
          "'architectures', '" +
          dir + "/pareto.csv' every ::1 using 3:4 with linespoints lw 2 title 'Pareto front'\n");
  nasrl_examples::run_gnuplot(out / "pareto.gp");
}

}  // namespace

int run_search(const Options& options, const rl::PpoConfig& config,
               const env::bullet::WalkerConfig& walker, const fs::path& out,
               core::Communicator& comm) {
  const bool root = comm.is_root();
  const auto space = arch::SearchSpace::mlp();
  if (root)
    std::cerr << "hyperppo_walker: " << comm.size() << " rank(s), " << space.size()
              << " architectures, " << rl::to_string(config.std_mode) << ", "
              << rl::sampling_mode_name(config.sampler) << " sampling, " << options.steps
              << " env steps\n";
  const auto wall_start = std::chrono::steady_clock::now();
  const auto stream = [&](pipeline::Stream name) {
    return pipeline::stream_seed(config.seed, name);
  };
  env::VecEnv<Walker> envs(config.num_envs, core::rank_seed(config.seed, comm.rank()),
                           config.env_threads, walker);
  Search trainer(config, space, envs, core::Rng{config.seed});
  if (comm.size() > 1) trainer.distribute(comm);
  if (!options.resume.empty()) {
    trainer.load_checkpoint(options.resume);
    if (root) std::cerr << "resumed at iteration " << trainer.iteration() << "\n";
  }

  // Probe curve: a fixed set spread over the space, one episode each, every probe_every
  // iterations. Appended on resume.
  env::VecEnv<Walker> eval_envs(options.eval_envs, stream(pipeline::Stream::evaluation_envs),
                                config.env_threads, walker);
  const std::vector<std::size_t> probe =
      options.probe_archs > 0 ? pipeline::spread_indices(space.size(), options.probe_archs)
                              : std::vector<std::size_t>{};
  const nasrl_examples::StopOnSignal stop(comm.size() == 1);
  pipeline::TrainingPlan training{options.steps,
                                  probe,
                                  options.probe_every,
                                  out / "curve.csv",
                                  stream(pipeline::Stream::probe),
                                  !options.resume.empty(),
                                  {},
                                  [&] { return stop.requested(); }};
  pipeline::train_search(trainer, training, eval_envs, comm);
  stop.finish(trainer, "hyperppo_walker");
  const double train_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  if (root)
    nasrl_examples::plot_training_curve(
        config.csv_log, out / "learning_curve.png", out / "curve.gp",
        "HyperPPO (" + rl::to_string(config.std_mode) + ") on the walker, sampled architectures");

  // Staged evaluation of the evaluated architectures (all, or --eval-archs spread over the
  // space): all on --eval-episodes, the best of each size class on fresh episodes, journaled.
  const std::vector<std::size_t> evaluated =
      pipeline::spread_indices(space.size(), options.eval_archs);
  eval::StagedOptions staged;
  staged.stages = {{options.eval_episodes, 0}};
  for (std::size_t k = 0; k < options.stage_episodes.size(); ++k)
    staged.stages.push_back(
        {options.stage_episodes[k], static_cast<std::size_t>(options.stage_keep[k])});
  staged.classes_per_octave = options.classes_per_octave;
  staged.seed = stream(pipeline::Stream::stages);
  const auto evaluate_subset = [&](const std::vector<std::size_t>& indices, int episodes,
                                   std::uint64_t seed) {
    if (root)
      std::fprintf(stderr, "evaluating %zu architectures on %d episodes each\n", indices.size(),
                   episodes);
    eval::EvalOptions stage_options;
    stage_options.episodes = episodes;
    stage_options.seed = seed;
    return eval::evaluate_all(
        comm,
        [&](std::size_t k) { return trainer.ghn().estimate(space.at(evaluated[indices[k]])); },
        indices.size(), eval_envs, trainer.obs_norm(), stage_options,
        nasrl::eval::walker_metrics<nasrl::env::bullet::WalkerInfo>);
  };
  pipeline::Journal journal(
      out / "journal",
      pipeline::trained_model_context(trainer) + " eval_archs " + std::to_string(evaluated.size()),
      root);
  const auto eval_start = std::chrono::steady_clock::now();
  eval::StagedResult evaluation =
      eval::staged_evaluation(journal.journaled(evaluate_subset), evaluated.size(), staged);
  const double eval_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - eval_start).count();
  if (!root) return 0;  // rank 0 alone fine-tunes, exports and writes the results
  const std::vector<int> percents{90, 80, 70, 60, 50};
  const auto picks = eval::select_thresholds(evaluation.finalists(), percents);
  const auto raw_picks =
      eval::select_thresholds(evaluation.finalists(), percents, eval::Normalisation::raw_ratio);
  // The export rule: the fewest-parameter finalist within --min-return-fraction of the reference
  // return (--reference-return, e.g. PPO 64-64's; 0: the best finalist's) and --max-fall-rate.
  const double reference =
      options.reference_return != 0 ? options.reference_return : picks.max.mean_return;
  const auto add_shortfall = [&](eval::ArchitectureResult& row) {
    row.metrics["return_shortfall"] = (reference - row.mean_return) / std::abs(reference);
  };
  for (auto& stage : evaluation.stages)
    for (auto& row : stage) add_shortfall(row);
  for (auto& row : evaluation.latest) add_shortfall(row);
  eval::write_csv(evaluation.latest, out / "architectures.csv");
  eval::write_csv(evaluation.finalists(), out / "finalists.csv");
  eval::write_csv(eval::survival_curve(evaluation.latest, 200), out / "survival.csv");
  eval::write_csv(eval::pareto_front(evaluation.latest), out / "pareto.csv");

  std::printf("\n%-24s %-18s %8s %12s %8s %12s %5s\n", "pick", "architecture", "params",
              "mean return", "falls %", "distance [m]", "eps");
  const auto print_row = [](const std::string& name, const eval::ArchitectureResult& row) {
    std::printf("%-24s %-18s %8ld %12.2f %8.1f %12.2f %5d\n", name.c_str(), row.arch.c_str(),
                static_cast<long>(row.params), row.mean_return, 100.0 * row.metrics.at("fall"),
                row.metrics.at("x_distance"), row.episodes);
  };
  print_row("max", picks.max);
  for (int p : percents) print_row(std::to_string(p) + " % (min-max)", picks.at(p));
  print_row("90 % (raw ratio)", raw_picks.at(90));

  TuningJob job{config, walker, options.eval_envs, staged.stages.back().episodes,
                stream(pipeline::Stream::tuning_confirmation)};
  const pipeline::ExportRule rule{
      {{"return_shortfall", 1.0 - options.min_return_fraction}, {"fall", options.max_fall_rate}}};
  const pipeline::FinetunePlan plan{
      options.finetune_steps, options.finetune_candidates, {}, options.classes_per_octave};
  pipeline::ExportTask<Walkable> task;
  task.estimate = [&](const arch::Architecture& arch) {
    return Walkable{trainer.ghn().estimate(arch), trainer.obs_norm()};
  };
  task.finetune = journal.journaled<Walkable>(
      [&](const arch::Architecture& arch) {
        auto tuned = finetune(job, trainer, arch, options.finetune_steps);
        add_shortfall(tuned.row);
        return tuned;
      },
      // Everything fine-tuning depends on besides the GHN: a journaled candidate is reused only
      // for the same.
      "steps " + std::to_string(options.finetune_steps) + " episodes " +
          std::to_string(job.episodes) + " seed " + std::to_string(job.eval_seed) + " walker " +
          std::to_string(walker.terrain_roughness) + " " + std::to_string(walker.physics_substeps) +
          " " + std::to_string(walker.max_episode_steps) + " config " + rl::to_json(config).dump(),
      pipeline::policy_file_store<Walkable>());
  task.report_row = print_row;
  task.report_note = [](const std::string& note) { std::printf("%s\n", note.c_str()); };
  const auto decision = pipeline::decide_export(evaluation, picks, rule, plan, task);
  // Judged again on episodes that chose nothing.
  TuningJob judge = job;
  judge.eval_seed = stream(pipeline::Stream::confirmation);
  eval::ArchitectureResult exported = confirm(judge, *decision.exported);
  add_shortfall(exported);
  print_row("exported (" + decision.source + ")", exported);
  const auto files = deploy::export_policy_files(decision.exported->policy,
                                                 decision.exported->obs_norm, out, "walker_policy");

  nlohmann::json results{{"env_steps", trainer.env_steps()},
                         {"train_seconds", train_seconds},
                         {"eval_seconds", eval_seconds},
                         {"architectures_in_space", space.size()},
                         {"architectures_evaluated", evaluated.size()},
                         {"eval_episodes", options.eval_episodes},
                         {"seed", config.seed},
                         {"std_mode", rl::to_string(config.std_mode)},
                         {"sampler", rl::sampling_mode_name(config.sampler)},
                         {"reference_return", reference},
                         {"rule",
                          {{"min_return_fraction", options.min_return_fraction},
                           {"max_fall_rate", options.max_fall_rate}}}};
  pipeline::add_picks(results, picks, raw_picks);
  pipeline::add_stages(results, staged, evaluation);
  pipeline::add_decision(results, decision);
  results["export"] = pipeline::row_json(exported);
  results["export"]["source"] = decision.source;
  results["export"]["rule_met"] = eval::within(exported, rule.limits);
  results["export"]["flash_bytes"] = files.float_header.flash_bytes;
  results["export"]["int8_flash_bytes"] = files.int8_header.flash_bytes;
  nasrl_examples::write_text(out / "results.json", results.dump(2) + "\n");
  plot_results(out, !probe.empty());
  std::printf("\nexported %s (%s, %s): %zu bytes of flash\n", (out / "policy.h").c_str(),
              decision.arch.c_str(), decision.source.c_str(), files.float_header.flash_bytes);

  // The seed's Table I for the 80 % pick, and PPO from scratch on --baseline-hidden, all on the
  // tuning episodes (those the fine-tuned candidates were judged on): after the export and its
  // results are on disk, which these PPO runs cannot then lose.
  std::optional<pipeline::TableOne> table;
  if (options.table_one) {
    pipeline::TableOneTask<Walkable> table_task;
    table_task.estimate = task.estimate;
    table_task.judge = [&](const Walkable& walkable) { return confirm(job, walkable); };
    table_task.finetune = [&](const arch::Architecture& arch, long steps) {
      return finetune(job, trainer, arch, steps);
    };
    table_task.from_scratch = [&](const arch::Architecture& arch, long steps) {
      return from_scratch(job, arch, steps);
    };
    table_task.report_row = print_row;
    const std::string& arch = picks.at(80).arch;
    std::optional<pipeline::Trained<Walkable>> tuned;
    if (decision.export_tuned && decision.arch == arch) tuned = *decision.tuned;
    // With the estimate's equal-steps peer: PPO from scratch for the search's steps alone.
    table = pipeline::table_one(arch::Architecture::parse(arch),
                                {trainer.env_steps(), train_seconds, options.finetune_steps, true},
                                table_task, std::move(tuned));
    for (auto& row : table->rows) add_shortfall(row.row);
  }
  std::optional<pipeline::Trained<Walkable>> baseline;
  if (!options.baseline_hidden.empty()) {
    const arch::Architecture widths{
        std::vector<Index>(options.baseline_hidden.begin(), options.baseline_hidden.end())};
    baseline = from_scratch(job, widths, trainer.env_steps() + options.finetune_steps);
    add_shortfall(baseline->row);
    print_row("ppo " + widths.to_string(), baseline->row);
  }
  if (table || baseline) {
    if (table) pipeline::add_table_one(results, *table);
    if (baseline) {
      results["baseline"] = pipeline::row_json(baseline->row);
      results["baseline"]["train_seconds"] = baseline->train_seconds;
    }
    nasrl_examples::write_text(out / "results.json", results.dump(2) + "\n");
  }
  std::printf("results in %s\n", out.c_str());
  return 0;
}

}  // namespace hyperppo_walker
