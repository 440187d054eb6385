#pragma once
// Goal trajectories of the single-quadrotor scenarios HyperPPO trained on (seed 000 §IV-D, after
// QuadSwarm): a static goal, a goal that jumps every U(4, 6) s, a random 3D Lissajous curve, and
// a chain of random quadratic Bézier curves (a new one every 5 s, each starting where the last
// ended). Pure geometry on core::Rng, no Bullet: the quadrotor samples one per episode.

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <string>
#include <string_view>

#include <Eigen/Core>

#include "nasrl/core/error.hpp"
#include "nasrl/core/rng.hpp"

namespace nasrl::env::bullet {

enum class Scenario : int { static_goal = 0, dynamic_goal = 1, lissajous = 2, bezier = 3 };
inline constexpr int num_scenarios = 4;
inline constexpr std::array<Scenario, num_scenarios> all_scenarios = {
    Scenario::static_goal, Scenario::dynamic_goal, Scenario::lissajous, Scenario::bezier};

inline const char* scenario_name(Scenario scenario) {
  switch (scenario) {
    case Scenario::static_goal:
      return "static_goal";
    case Scenario::dynamic_goal:
      return "dynamic_goal";
    case Scenario::lissajous:
      return "lissajous";
    case Scenario::bezier:
      return "bezier";
  }
  return "unknown";
}

inline Scenario parse_scenario(std::string_view name) {
  for (Scenario scenario : all_scenarios)
    if (name == scenario_name(scenario)) return scenario;
  core::fail("parse_scenario: '", std::string(name),
             "', expected one of static_goal, dynamic_goal, lissajous, bezier");
}

// The box goals are drawn from (world frame, metres): inside the 10 x 10 x 10 room, away from
// walls and well above the floor.
struct GoalRegion {
  Eigen::Vector3d low{-3.0, -3.0, 0.5};
  Eigen::Vector3d high{3.0, 3.0, 3.0};
};

class GoalTrajectory {
 public:
  static constexpr double min_jump_interval = 4.0;  // s, dynamic_goal
  static constexpr double max_jump_interval = 6.0;
  static constexpr double bezier_duration = 5.0;  // s per curve
  static constexpr double bezier_reach = 2.0;     // m, control/end points within this of the start
  static constexpr double min_lissajous_rate = 0.3;  // rad/s per axis
  static constexpr double max_lissajous_rate = 0.8;

  void reset(Scenario scenario, const GoalRegion& region, core::Rng& rng) {
    core::require((region.high - region.low).minCoeff() >= 0.0, "GoalTrajectory: goal region low (",
                  region.low.transpose(), ") above high (", region.high.transpose(), ")");
    scenario_ = scenario;
    region_ = region;
    goal_ = random_point(rng);
    switch (scenario_) {
      case Scenario::static_goal:
        break;
      case Scenario::dynamic_goal:
        next_change_ = rng.uniform(min_jump_interval, max_jump_interval);
        break;
      case Scenario::lissajous: {
        const Eigen::Vector3d half = 0.5 * (region_.high - region_.low);
        center_ = 0.5 * (region_.high + region_.low);
        for (int k = 0; k < 3; ++k) {
          amplitude_[k] = half[k] * rng.uniform(0.3, 1.0);
          rate_[k] = rng.uniform(min_lissajous_rate, max_lissajous_rate);
          phase_[k] = rng.uniform(0.0, 2.0 * std::numbers::pi);
        }
        goal_ = lissajous_at(0.0);
        break;
      }
      case Scenario::bezier:
        next_change_ = 0.0;
        start_new_bezier(goal_, 0.0, rng);
        break;
    }
  }

  // The goal at time t (seconds since reset); t must not decrease within an episode, since the
  // jumping and Bézier goals draw their next pieces from `rng` as time passes.
  const Eigen::Vector3d& advance_to(double t, core::Rng& rng) {
    switch (scenario_) {
      case Scenario::static_goal:
        break;
      case Scenario::dynamic_goal:
        while (t >= next_change_) {
          goal_ = random_point(rng);
          next_change_ += rng.uniform(min_jump_interval, max_jump_interval);
        }
        break;
      case Scenario::lissajous:
        goal_ = lissajous_at(t);
        break;
      case Scenario::bezier: {
        while (t >= next_change_) start_new_bezier(bezier_[2], next_change_, rng);
        const double s = (t - segment_start_) / bezier_duration;
        goal_ = (1 - s) * (1 - s) * bezier_[0] + 2 * (1 - s) * s * bezier_[1] + s * s * bezier_[2];
        break;
      }
    }
    return goal_;
  }

  // Turns the trajectory into a static goal at `goal` (tests, scripted evaluation).
  void hold(const Eigen::Vector3d& goal) {
    scenario_ = Scenario::static_goal;
    goal_ = goal;
  }

  [[nodiscard]] const Eigen::Vector3d& goal() const { return goal_; }
  [[nodiscard]] Scenario scenario() const { return scenario_; }

  // A point of the goal region, uniformly.
  Eigen::Vector3d random_point(core::Rng& rng) const {
    Eigen::Vector3d p;
    for (int k = 0; k < 3; ++k) p[k] = rng.uniform(region_.low[k], region_.high[k]);
    return p;
  }

 private:
  Eigen::Vector3d lissajous_at(double t) const {
    Eigen::Vector3d p;
    for (int k = 0; k < 3; ++k)
      p[k] = center_[k] + amplitude_[k] * std::sin(rate_[k] * t + phase_[k]);
    return p;
  }

  void start_new_bezier(const Eigen::Vector3d& start, double t0, core::Rng& rng) {
    bezier_[0] = start;
    for (int point = 1; point <= 2; ++point)
      for (int k = 0; k < 3; ++k)
        bezier_[point][k] = std::clamp(start[k] + rng.uniform(-bezier_reach, bezier_reach),
                                       region_.low[k], region_.high[k]);
    segment_start_ = t0;
    next_change_ = t0 + bezier_duration;
  }

  Scenario scenario_ = Scenario::static_goal;
  GoalRegion region_{};
  Eigen::Vector3d goal_ = Eigen::Vector3d::Zero();
  double next_change_ = 0.0;
  Eigen::Vector3d center_ = Eigen::Vector3d::Zero(), amplitude_ = Eigen::Vector3d::Zero(),
                  rate_ = Eigen::Vector3d::Zero(), phase_ = Eigen::Vector3d::Zero();
  std::array<Eigen::Vector3d, 3> bezier_{};
  double segment_start_ = 0.0;
};

}  // namespace nasrl::env::bullet
