// The main job's reports: gnuplot figures, the exported policy's trajectory, and the table over
// seeds (seeds.md, seeds.json).

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>

#include "../common/output_files.hpp"
#include "../common/quad_robustness.hpp"
#include "../common/seed_stats.hpp"
#include "job.hpp"
#include "nasrl/core/error.hpp"
#include "nasrl/env/bullet/quadrotor_controller.hpp"
#include "nasrl/eval/evaluate.hpp"
#include "nasrl/eval/scripted_policy.hpp"
#include "nasrl/eval/task_metrics.hpp"

namespace hyperppo_quadrotor {

using namespace nasrl;
using nasrl_examples::mean_std;
using nasrl_examples::run_gnuplot;
using nasrl_examples::write_text;

namespace {

void plot(const fs::path& out, const std::string& name, const std::string& script) {
  write_text(out / (name + ".gp"), script);
  run_gnuplot(out / (name + ".gp"));
}

std::string header(const fs::path& out, const std::string& png, const char* size) {
  return std::string("set terminal pngcairo size ") + size + "\nset output '" +
         (out / png).string() + "'\nset datafile separator ','\n";
}

}  // namespace

eval::ArchitectureResult scripted_reference(const env::bullet::QuadrotorConfig& config,
                                            const eval::EvalOptions& episodes, int num_envs,
                                            int threads) {
  using Plain = env::bullet::Quadrotor;
  const auto controller = [hover = env::bullet::HoverController(config.dynamics)](
                              const Plain::Observation& obs) { return hover.action(obs); };
  eval::ScriptedPolicy<Plain, decltype(controller)> scripted(controller, "HoverController");
  env::VecEnv<Plain> envs(num_envs, /*seed=*/1, threads, config);
  return eval::evaluate_policy(scripted, envs, eval::raw_observations<Plain>(), episodes,
                               nasrl::eval::hover_metrics_of<nasrl::env::bullet::Quadrotor>);
}

void record_trajectory(const Policy& policy, const ObsNorm& obs_norm,
                       const env::bullet::QuadrotorConfig& config, bool goal_shift,
                       std::uint64_t start_seed, const fs::path& path) {
  with_judged_env(goal_shift, [&]<class E>() {
    Policy acting = policy;
    E quad(config);
    auto obs = quad.reset(start_seed);
    Batch<float, E::obs_dim> x(E::obs_dim, 1);
    std::ofstream csv(path);
    csv << "t,x,y,z,goal_x,goal_y,goal_z\n";
    const auto write = [&](double t) {
      const Eigen::Vector3d p = quad.position(), g = quad.goal();
      csv << t << ',' << p.x() << ',' << p.y() << ',' << p.z() << ',' << g.x() << ',' << g.y()
          << ',' << g.z() << '\n';
    };
    write(0.0);
    for (int t = 0; t < quad.max_episode_steps(); ++t) {
      obs_norm.normalize(obs, x);
      const auto step = quad.step(acting.forward(x).col(0).template cast<double>());
      write((t + 1) * E::control_dt);
      obs = step.observation;
      if (step.terminated || step.truncated) break;
    }
  });
}

void plot_all(const fs::path& out, bool have_curve, const std::string& trajectory_title,
              double hover_distance) {
  const auto file = [&](const char* name) {
    std::string quoted(1, '\'');  // appended, not "'" + string: g++ 12's -Wrestrict misfires
    quoted += (out / name).string();
    quoted += '\'';
    return quoted;
  };
  if (have_curve)
    plot(out, "curve",
         header(out, "learning_curve.png", "1100,420") +
             "set multiplot layout 1,2\nset xlabel 'env steps'\nset ylabel 'mean return (probe "
             "set)'\nset key bottom right\nplot " +
             file("curve.csv") +
             " every ::1 using 1:2 with lines title 'max', '' every ::1 using 1:4 with lines "
             "title '90 %', '' every ::1 using 1:6 with lines title '80 %'\nset ylabel "
             "'parameters'\nset logscale y\nplot " +
             file("curve.csv") +
             " every ::1 using 1:3 with lines title 'max', '' every ::1 using 1:5 with lines "
             "title '90 %', '' every ::1 using 1:7 with lines title '80 %'\nunset multiplot\n");
  plot(out, "survival",
       header(out, "survival.png", "700,450") +
           "set xlabel 'mean return x'\nset ylabel 'architectures with return >= x'\nplot " +
           file("survival.csv") + " every ::1 using 1:2 with lines lw 2 notitle\n");
  plot(out, "pareto",
       header(out, "pareto.png", "700,450") +
           "set logscale x\nset xlabel 'parameters'\nset ylabel 'mean return'\nplot " +
           file("architectures.csv") +
           " every ::1 using 3:4 with points pt 7 ps 0.3 title 'all architectures', " +
           file("finalists.csv") +
           " every ::1 using 3:4 with points pt 6 ps 1 title 'finalists', " + file("pareto.csv") +
           " every ::1 using 3:4 with linespoints lw 2 title 'Pareto front'\n");
  // Left the path seen from above (equal axes, so that 0.1 m looks like 0.1 m), right its
  // distance to the goal over time against the export rule's bound.
  const std::string csv = file("trajectory.csv");
  plot(out, "trajectory",
       header(out, "trajectory.png", "1200,520") + "set multiplot layout 1,2 title \"" +
           trajectory_title +
           "\" noenhanced\nset size ratio -1\nset xlabel 'x [m]'\nset ylabel 'y [m]'\n"
           "set key bottom right\nplot " +
           csv + " every ::1 using 2:3 with lines lw 2 title 'policy (top view)', " + csv +
           " every ::1::1 using 2:3 with points pt 9 ps 2 title 'start', " + csv +
           " every 100::1 using 5:6 with points pt 7 ps 2.5 lc rgb 'red' title 'goal'\n"
           "set size noratio\nset xlabel 't [s]'\nset ylabel 'distance to the goal [m]'\n"
           "set logscale y\nset key top right\nplot " +
           csv +
           " every ::1 using 1:(sqrt(($2-$5)**2 + ($3-$6)**2 + ($4-$7)**2)) with lines lw 2 "
           "title 'policy', " +
           std::to_string(hover_distance) +
           " with lines dt 2 title 'export rule'\nunset multiplot\n");
}

namespace {

std::string cell(const nlohmann::json& row) {
  char text[120];
  std::snprintf(text, sizeof text, "%s (%ld): %.3f m, %.0f %%",
                row.at("arch").get<std::string>().c_str(), row.at("params").get<long>(),
                row.at("distance_last_5s").get<double>(), 100.0 * row.at("crash").get<double>());
  return text;
}

}  // namespace

void write_seed_table(const std::vector<nlohmann::json>& results, const Options& options,
                      const fs::path& out) {
  core::require(!results.empty(), "write_seed_table: no results");
  std::string md =
      "| seed | best (max) | min-max 80 % | export rule (GHN) | exported | hovering "
      "finalists | of them <= 300 params | hovering on stage 0 (<= 300 params) |\n"
      "|---|---|---|---|---|---:|---:|---:|\n";
  std::vector<double> best_distance, export_distance, export_crash, export_params, hovering,
      small_hovering;
  // The bar the best architecture is held to: a hover within 0.10 m, no crash.
  constexpr double close_hover = 0.10;
  long rule_met = 0, best_hovers_closely = 0, goal_shift = 0;
  for (const auto& r : results) {
    const auto& counts = r.at("counts");
    const auto& exported = r.at("export");
    md += "| " + std::to_string(r.at("seed").get<long>()) + " | " + cell(r.at("max")) + " | " +
          cell(r.at("min_max").at("80")) + " | " +
          (r.at("export_rule").contains("ghn") ? cell(r.at("export_rule").at("ghn")) : "none") +
          " | " + cell(exported) + ", " + exported.at("source").get<std::string>() + " | " +
          std::to_string(counts.at("hovering_finalists").get<long>()) + " / " +
          std::to_string(counts.at("finalists").get<long>()) + " | " +
          std::to_string(counts.at("hovering_small_finalists").get<long>()) + " | " +
          std::to_string(counts.at("hovering_first_stage").get<long>()) + " (" +
          std::to_string(counts.at("hovering_small_first_stage").get<long>()) + ") |\n";
    best_distance.push_back(r.at("max").at("distance_last_5s").get<double>());
    export_distance.push_back(exported.at("distance_last_5s").get<double>());
    export_crash.push_back(100.0 * exported.at("crash").get<double>());
    export_params.push_back(static_cast<double>(exported.at("params").get<long>()));
    hovering.push_back(static_cast<double>(counts.at("hovering_finalists").get<long>()));
    small_hovering.push_back(
        static_cast<double>(counts.at("hovering_small_finalists").get<long>()));
    rule_met += exported.at("rule_met").get<bool>() ? 1 : 0;
    best_hovers_closely += r.at("max").at("distance_last_5s").get<double>() <= close_hover &&
                           r.at("max").at("crash").get<double>() == 0.0;
    goal_shift += r.value("goal_shift", false);
  }
  md += "| mean ± std | " + mean_std(best_distance, 3) + " m | | | " + mean_std(export_params, 0) +
        " params, " + mean_std(export_distance, 3) + " m, " + mean_std(export_crash, 1) + " % | " +
        mean_std(hovering, 1) + " | " + mean_std(small_hovering, 1) + " | |\n";
  char line[200];
  std::snprintf(
      line, sizeof line,
      "\nThe exported policy meets the rule (<= %.2f m over the last 5 s, <= %.0f %% "
      "crashes, %d episodes) in %ld of %zu seeds.\n",
      options.hover_distance, 100.0 * options.max_crash_rate,
      options.stage_episodes.empty() ? options.eval_episodes : options.stage_episodes.back(),
      rule_met, results.size());
  md += line;
  std::snprintf(line, sizeof line,
                "The best architecture hovers within %.2f m with no crash in %ld of %zu seeds.\n",
                close_hover, best_hovers_closely, results.size());
  md += line;
  if (goal_shift > 0) {
    std::snprintf(line, sizeof line,
                  "%ld of the %zu seeds judged every policy with the goal shift "
                  "(QuadrotorWithGoalShift).\n",
                  goal_shift, results.size());
    md += line;
  }
  if (results.front().contains("table_1")) {
    const char* rows[] = {"ghn_estimate", "ghn_finetuned", "ppo_scratch_finetune_steps",
                          "ppo_scratch_all_steps"};
    md +=
        "\n| seed | exported architecture | GHN estimate | GHN + fine-tuning | PPO from scratch, "
        "fine-tuning steps | PPO from scratch, search + fine-tuning steps |\n"
        "|---|---|---|---|---|---|\n";
    for (const auto& r : results) {
      const auto& table = r.at("table_1");
      md += "| " + std::to_string(r.at("seed").get<long>()) + " | " +
            r.at("export").at("arch").get<std::string>();
      for (const char* name : rows)
        md += " | " + (table.contains(name) ? cell(table.at(name)) : "-");
      md += " |\n";
    }
  }
  write_text(out / "seeds.md", md);
  write_text(out / "seeds.json", nlohmann::json(results).dump(2) + "\n");
  std::printf("\n%s", md.c_str());
}

}  // namespace hyperppo_quadrotor
