#pragma once
// What the quadrotor examples share about robustness: the airframe randomisation that
// `--randomize` trains with and the judgement of a policy on K randomised
// airframes (`--airframes K`): per airframe its hover error and crash rate, then the worst and the
// mean over the airframes, and how many airframes it flies within the limits: on many airframes
// (a fresh set of 100, say) that share estimates how often a set of 10 holds a failing one.

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "nasrl/env/bullet/quadrotor.hpp"
#include "nasrl/eval/evaluate.hpp"
#include "nasrl/eval/selection.hpp"
#include "nasrl/eval/task_metrics.hpp"
#include "nasrl/eval/variants.hpp"
#include "nasrl/rl/running_norm.hpp"

namespace nasrl_examples {

// --randomize: a new airframe per episode (QuadrotorConfig::randomize at its default ranges,
// action latency included) and QuadSwarm's default sensor noise.
inline nasrl::env::bullet::QuadrotorConfig randomized(nasrl::env::bullet::QuadrotorConfig config) {
  config.randomize.enabled = true;
  config.sensor_noise = nasrl::env::bullet::QuadrotorSensorNoise::quadswarm();
  return config;
}

struct AirframeJudging {
  int airframes = 0;  // 0: none
  int episodes_per_airframe = 10;
  std::uint64_t seed = 0;  // the airframes and the episodes' start states
  int threads = 2;
  // An airframe is flown when its hover error and crash rate are within these (issue 19's
  // sim-to-real target: 0.35 m, 5 %).
  double distance_limit = 0.35;  // m
  double crash_limit = 0.05;
};

// --airframes, --airframe-episodes and the limits of a flown airframe, in the Robustness group of
// --help.
inline void add_airframe_options(CLI::App& app, AirframeJudging& judging) {
  app.add_option("--airframes", judging.airframes,
                 "judge the policy on this many randomised airframes (0: none)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber)
      ->group("Robustness");
  app.add_option("--airframe-episodes", judging.episodes_per_airframe,
                 "episodes on each randomised airframe")
      ->capture_default_str()
      ->check(CLI::PositiveNumber)
      ->group("Robustness");
  app.add_option("--airframe-distance-limit", judging.distance_limit,
                 "count an airframe as flown when its hover error is at most this [m]")
      ->capture_default_str()
      ->check(CLI::PositiveNumber)
      ->group("Robustness");
  app.add_option("--airframe-crash-limit", judging.crash_limit, "and its crash rate at most this")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1.0))
      ->group("Robustness");
}

// `policy` on `judging.airframes` airframes drawn around `nominal` as --randomize draws them;
// prints one line per airframe and returns them with the worst and the mean as JSON. E is the
// environment the policy observes (the quadrotor, or a wrapper with its config).
template <class E = nasrl::env::bullet::Quadrotor, class Policy, int NormDim>
nlohmann::json judge_on_airframes(const Policy& policy,
                                  const nasrl::core::RunningNorm<NormDim>& obs_norm,
                                  const nasrl::env::bullet::QuadrotorConfig& nominal,
                                  const AirframeJudging& judging, const std::string& label) {
  const auto airframes = nasrl::env::bullet::randomized_airframes(randomized(nominal),
                                                                  judging.airframes, judging.seed);
  nasrl::eval::EvalOptions options;
  options.episodes = judging.episodes_per_airframe;
  options.seed = judging.seed + 1;
  const auto rows = nasrl::eval::evaluate_variants<E>(
      policy, obs_norm, airframes, options, judging.threads,
      nasrl::eval::hover_metrics_of<nasrl::env::bullet::Quadrotor>);
  nlohmann::json json{{"episodes_per_airframe", judging.episodes_per_airframe},
                      {"seed", judging.seed}};
  std::printf("\n%s on %d randomised airframes, %d episodes each:\n", label.c_str(),
              judging.airframes, judging.episodes_per_airframe);
  std::printf("%8s %9s %7s %8s %8s %8s %12s %8s\n", "airframe", "mass [g]", "t2w", "settle",
              "latency", "bias", "dist 5s [m]", "crash %");
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const auto& d = airframes[k].dynamics;
    const double bias = airframes[k].sensor_noise.angular_velocity_bias.norm();
    const double distance = rows[k].metrics.at("distance_last_5s");
    const double crash = rows[k].metrics.at("crash");
    std::printf("%8zu %9.2f %7.3f %8.3f %8d %8.4f %12.3f %8.1f\n", k, 1000.0 * d.mass,
                d.thrust_to_weight, d.motor_settle_time, d.action_latency, bias, distance,
                100.0 * crash);
    json["airframes"].push_back({{"mass", d.mass},
                                 {"thrust_to_weight", d.thrust_to_weight},
                                 {"motor_settle_time", d.motor_settle_time},
                                 {"action_latency", d.action_latency},
                                 {"gyro_bias_norm", bias},
                                 {"distance_last_5s", distance},
                                 {"crash", crash},
                                 {"mean_return", rows[k].mean_return}});
  }
  for (const char* metric : {"distance_last_5s", "crash"}) {
    const auto summary = nasrl::eval::summarize_variants(rows, metric);
    json["worst"][metric] = summary.worst;
    json["mean"][metric] = summary.mean;
    json["worst_airframe"][metric] = summary.worst_variant;
  }
  const std::vector<nasrl::eval::MetricLimit> limits{{"distance_last_5s", judging.distance_limit},
                                                     {"crash", judging.crash_limit}};
  const auto flown = std::count_if(
      rows.begin(), rows.end(), [&](const auto& row) { return nasrl::eval::within(row, limits); });
  json["flown"] = {{"airframes", flown},
                   {"distance_limit", judging.distance_limit},
                   {"crash_limit", judging.crash_limit}};
  std::printf(
      "worst: %.3f m, %.1f %% crashes; mean: %.3f m, %.1f %% crashes; flown within %.2f m and "
      "%.0f %% crashes: %td of %d airframes\n",
      json["worst"]["distance_last_5s"].get<double>(), 100.0 * json["worst"]["crash"].get<double>(),
      json["mean"]["distance_last_5s"].get<double>(), 100.0 * json["mean"]["crash"].get<double>(),
      judging.distance_limit, 100.0 * judging.crash_limit, flown, judging.airframes);
  return json;
}

}  // namespace nasrl_examples
