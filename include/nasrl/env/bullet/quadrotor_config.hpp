#pragma once
// bullet::Quadrotor's config and per-step info, and what is drawn from the config per episode:
// the scenario, and (randomize.enabled) the airframe.

#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "nasrl/core/error.hpp"
#include "nasrl/core/rng.hpp"
#include "nasrl/env/bullet/quadrotor_airframe.hpp"
#include "nasrl/env/bullet/quadrotor_scenarios.hpp"
#include "nasrl/env/bullet/replay_snapshot.hpp"

namespace nasrl::env::bullet {

struct QuadrotorConfig {
  QuadrotorDynamics dynamics = crazyflie_quadswarm();
  // Relative probabilities of static_goal, dynamic_goal, lissajous, bezier (one drawn per
  // episode); the default is HyperPPO's even mixture.
  std::array<double, num_scenarios> scenario_weights{1.0, 1.0, 1.0, 1.0};
  bool thrust_noise = true;
  double episode_seconds = 15.0;
  bool end_episode_on_crash = false;
  QuadrotorSensorNoise sensor_noise{};
  GoalRegion goal_region{};
  double spawn_box = 2.0;              // reset position within +-spawn_box of the goal per axis
  double min_spawn_height = 0.75;      // m
  QuadrotorRandomization randomize{};  // a new airframe around dynamics, sensor_noise per episode

  static QuadrotorConfig only(Scenario scenario) {
    QuadrotorConfig config;
    config.scenario_weights.fill(0.0);
    config.scenario_weights[static_cast<std::size_t>(scenario)] = 1.0;
    return config;
  }
};

inline void add_to_fingerprint(ConfigFingerprint& f, const std::string& group,
                               const GoalRegion& region) {
  f.fields<GoalRegion>(group, {"low", "high"}, region.low, region.high);
}

inline void add_to_fingerprint(ConfigFingerprint& f, const std::string& group,
                               const QuadrotorConfig& c) {
  f.fields<QuadrotorConfig>(
      group,
      {"dynamics", "scenario_weights", "thrust_noise", "episode_seconds", "end_episode_on_crash",
       "sensor_noise", "goal_region", "spawn_box", "min_spawn_height", "randomize"},
      c.dynamics, c.scenario_weights, c.thrust_noise, c.episode_seconds, c.end_episode_on_crash,
      c.sensor_noise, c.goal_region, c.spawn_box, c.min_spawn_height, c.randomize);
}

// `count` fixed airframes drawn around `config`'s as its randomisation would draw them, each as a
// config with randomisation off: the same airframe for every episode (evaluation per airframe).
inline std::vector<QuadrotorConfig> randomized_airframes(const QuadrotorConfig& config, int count,
                                                         std::uint64_t seed) {
  core::require(count >= 1, "randomized_airframes: count = ", count, ", expected >= 1");
  core::Rng rng(seed);
  std::vector<QuadrotorConfig> airframes;
  for (int k = 0; k < count; ++k) {
    const QuadrotorAirframe drawn =
        randomized_airframe({config.dynamics, config.sensor_noise}, config.randomize, rng);
    QuadrotorConfig fixed = config;
    fixed.dynamics = drawn.dynamics;
    fixed.sensor_noise = drawn.sensor_noise;
    fixed.randomize.enabled = false;
    airframes.push_back(fixed);
  }
  return airframes;
}

struct QuadrotorInfo {
  double distance_to_goal = 0.0;       // m, after this step
  double mean_distance_to_goal = 0.0;  // m, over the episode's steps so far (tracking metric)
  bool on_floor = false;               // touching the floor at the end of this step
  bool crashed = false;                // touched the floor at any time in this episode
  bool physics_diverged = false;
  Scenario scenario = Scenario::static_goal;
};

inline constexpr double max_episode_seconds = 600.0;

// `highest_spawn`: the top of the room less a margin, where spawns are clamped to.
inline void validate(const QuadrotorConfig& c, double control_dt, double highest_spawn) {
  validate_airframe(c.dynamics, c.sensor_noise, "Quadrotor");
  bullet::validate(c.randomize);
  double total = 0.0;
  for (double w : c.scenario_weights) {
    core::require(std::isfinite(w) && w >= 0.0, "Quadrotor: scenario weight ", w,
                  ", expected a finite value >= 0");
    total += w;
  }
  core::require(total > 0.0, "Quadrotor: all scenario weights are 0, expected at least one > 0");
  // The upper bound caps the episode log each env reserves (an episode's actions).
  core::require(c.episode_seconds >= control_dt && c.episode_seconds <= max_episode_seconds,
                "Quadrotor: episode_seconds = ", c.episode_seconds, ", expected ", control_dt, "..",
                max_episode_seconds);
  // Spawns are clamped to [min_spawn_height, highest_spawn]: the bound must leave that range.
  core::require(std::isfinite(c.spawn_box) && c.spawn_box >= 0.0 && c.min_spawn_height > 0.0 &&
                    c.min_spawn_height <= highest_spawn,
                "Quadrotor: spawn_box = ", c.spawn_box, ", min_spawn_height = ", c.min_spawn_height,
                ", expected a finite spawn_box >= 0 and 0 < min_spawn_height <= ", highest_spawn);
}

inline Scenario sample_scenario(const QuadrotorConfig& config, core::Rng& rng) {
  double total = 0.0;
  for (double w : config.scenario_weights) total += w;
  double u = rng.uniform() * total;
  for (int k = 0; k < num_scenarios; ++k) {
    const double w = config.scenario_weights[static_cast<std::size_t>(k)];
    if (w > 0.0 && u < w) return all_scenarios[static_cast<std::size_t>(k)];
    u -= w;
  }
  for (int k = num_scenarios - 1; k >= 0; --k)  // rounding left u just above the last weight
    if (config.scenario_weights[static_cast<std::size_t>(k)] > 0.0)
      return all_scenarios[static_cast<std::size_t>(k)];
  return Scenario::static_goal;
}

}  // namespace nasrl::env::bullet
