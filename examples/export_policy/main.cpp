// export_policy — from a trained policy file to the microcontroller: reads a policy.ckpt
// (deploy::save_policy; ppo_quadrotor and hyperppo_quadrotor write one), writes its C99 header in
// float and int8 with the flash, RAM and normaliser bytes of each, and, for a quadrotor policy,
// flies it on the nominal airframe and on K randomised ones before anything goes to the chip
// (18 inputs: the quadrotor's observation, with --goal-shift as the firmware shifts it by the
// error integral; 21: with the error integral beside it).
//   export_policy out/hyperppo_quadrotor/policy.ckpt --out firmware --name quad_policy
//   export_policy policy.ckpt --airframes 10 --flash-budget 262144
// Outputs in --out: NAME.h (float), NAME_int8.h, export.json (the sizes and, with --airframes,
// the hover error and crash rate per airframe, worst and mean).

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <filesystem>
#include <iostream>
#include <string>
#include <type_traits>

#include "../common/help_format.hpp"
#include "../common/output_files.hpp"
#include "../common/quad_robustness.hpp"
#include "nasrl/deploy/c_header.hpp"
#include "nasrl/deploy/policy_file.hpp"
#include "nasrl/env/bullet/quadrotor.hpp"
#include "nasrl/env/bullet/quadrotor_error_integral.hpp"
#include "nasrl/env/vec_env.hpp"
#include "nasrl/eval/evaluate.hpp"
#include "nasrl/eval/task_metrics.hpp"

namespace fs = std::filesystem;
using namespace nasrl;
using Quad = env::bullet::Quadrotor;
using QuadWithIntegral = env::bullet::QuadrotorWithErrorIntegral;
using QuadWithGoalShift = env::bullet::QuadrotorWithGoalShift;

namespace {

nlohmann::json report_json(const deploy::ExportReport& report, const fs::path& path) {
  return {{"header", path.string()},
          {"params", report.params},
          {"parameter_bytes", report.parameter_bytes},
          {"normaliser_bytes", report.normaliser_bytes},
          {"flash_bytes", report.flash_bytes},
          {"stack_bytes", report.stack_bytes}};
}

// The check flights: the policy, observing the quadrotor as E, on the nominal airframe and on
// judging.airframes randomised ones; adds "nominal" and "airframes" to `results`.
template <class E>
void check_flights(const deploy::PolicyFile& file, const nasrl_examples::AirframeJudging& judging,
                   int nominal_episodes, nlohmann::json& results) {
  const auto quad = env::bullet::QuadrotorConfig::only(env::bullet::Scenario::static_goal);
  env::VecEnv<E> envs(nominal_episodes, judging.seed, judging.threads, quad);
  eval::EvalOptions options;
  options.episodes = nominal_episodes;
  options.seed = judging.seed + 1;
  const auto nominal =
      eval::evaluate_policy(file.policy, envs, file.obs_norm, options,
                            nasrl::eval::hover_metrics_of<nasrl::env::bullet::Quadrotor>);
  std::printf("nominal airframe, %d episodes: %.3f m, %.1f %% crashes\n", nominal_episodes,
              nominal.metrics.at("distance_last_5s"), 100.0 * nominal.metrics.at("crash"));
  results["nominal"] = {{"episodes", nominal_episodes},
                        {"distance_last_5s", nominal.metrics.at("distance_last_5s")},
                        {"crash", nominal.metrics.at("crash")}};
  const std::string label = results["arch"].get<std::string>() +
                            (std::is_same_v<E, QuadWithGoalShift> ? " (goal shift)" : "");
  results["airframes"] =
      nasrl_examples::judge_on_airframes<E>(file.policy, file.obs_norm, quad, judging, label);
}

}  // namespace

int main(int argc, char** argv) {
  std::string policy_path, out_dir = "out/export_policy", name = "quad_policy";
  deploy::ExportOptions budgets;
  nasrl_examples::AirframeJudging judging;
  int nominal_episodes = 100;
  CLI::App app{
      "Export a trained policy file as C headers (float and int8) and, for a quadrotor "
      "policy, judge it on randomised airframes first."};
  nasrl_examples::use_help_format(app);
  app.add_option("policy", policy_path, "policy file (deploy::save_policy)")->required();
  app.add_option("--out", out_dir, "output folder")->capture_default_str()->group("Run");
  app.add_option("--name", name, "C identifier prefix of the exported functions")
      ->capture_default_str()
      ->group("Export");
  app.add_option("--flash-budget", budgets.flash_budget_bytes, "bytes of flash the policy may use")
      ->capture_default_str()
      ->group("Export");
  app.add_option("--ram-budget", budgets.ram_budget_bytes, "bytes of RAM (stack) it may use")
      ->capture_default_str()
      ->group("Export");
  nasrl_examples::add_airframe_options(app, judging);
  app.add_option("--nominal-episodes", nominal_episodes, "episodes on the nominal airframe")
      ->capture_default_str()
      ->check(CLI::PositiveNumber)
      ->group("Evaluation");
  app.add_option("--seed", judging.seed, "airframes and start states")
      ->capture_default_str()
      ->group("Run");
  app.add_option("--threads", judging.threads, "environment threads")
      ->capture_default_str()
      ->group("Run");
  bool goal_shift = false;
  app.add_flag("--goal-shift", goal_shift,
               "fly an 18-input policy with the integral of its position error shifting the goal "
               "it sees (env::bullet::QuadrotorWithGoalShift; the firmware must do the same)")
      ->group("Evaluation");
  CLI11_PARSE(app, argc, argv);

  try {
    const deploy::PolicyFile file = deploy::load_policy(fs::path(policy_path));
    const fs::path out = out_dir;
    fs::create_directories(out);
    nlohmann::json results{{"policy", policy_path}, {"arch", eval::detail::arch_text(file.policy)}};
    deploy::ExportOptions float_options = budgets;
    const fs::path float_path = out / (name + ".h");
    results["float"] = report_json(
        deploy::export_c_header(file.policy, file.obs_norm, float_path, name, float_options),
        float_path);
    deploy::ExportOptions int8_options = budgets;
    int8_options.format = deploy::WeightFormat::int8;
    const fs::path int8_path = out / (name + "_int8.h");
    results["int8"] = report_json(
        deploy::export_c_header(file.policy, file.obs_norm, int8_path, name, int8_options),
        int8_path);
    std::printf("%s (%s): float %zu bytes of flash, int8 %zu, normaliser %zu of them, stack %zu\n",
                policy_path.c_str(), results["arch"].get<std::string>().c_str(),
                results["float"]["flash_bytes"].get<std::size_t>(),
                results["int8"]["flash_bytes"].get<std::size_t>(),
                results["float"]["normaliser_bytes"].get<std::size_t>(),
                results["float"]["stack_bytes"].get<std::size_t>());

    if (judging.airframes > 0) {
      const Index inputs = file.policy.input_size();
      core::require((inputs == Quad::obs_dim || inputs == QuadWithIntegral::obs_dim) &&
                        file.policy.output_size() == Quad::act_dim,
                    "--airframes: the policy maps ", inputs, " inputs to ",
                    file.policy.output_size(), " outputs, expected a quadrotor's ", Quad::obs_dim,
                    " (or ", QuadWithIntegral::obs_dim, " with the error integral) to ",
                    Quad::act_dim);
      core::require(!goal_shift || inputs == Quad::obs_dim, "--goal-shift: the policy reads ",
                    inputs, " inputs, expected the quadrotor's ", Quad::obs_dim);
      results["goal_shift"] = goal_shift;
      if (goal_shift)
        check_flights<QuadWithGoalShift>(file, judging, nominal_episodes, results);
      else if (inputs == Quad::obs_dim)
        check_flights<Quad>(file, judging, nominal_episodes, results);
      else
        check_flights<QuadWithIntegral>(file, judging, nominal_episodes, results);
    }
    nasrl_examples::write_text(out / "export.json", results.dump(2) + "\n");
    std::printf("wrote %s, %s and %s\n", float_path.c_str(), int8_path.c_str(),
                (out / "export.json").c_str());
  } catch (const std::exception& error) {
    std::cerr << "export_policy: " << error.what() << "\n";
    return 1;
  }
  return 0;
}
