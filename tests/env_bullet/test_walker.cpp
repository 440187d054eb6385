#include <LinearMath/btAlignedAllocator.h>
#include <catch2/catch.hpp>
#include <nasrl/core/rng.hpp>
#include <nasrl/env/bullet/walker.hpp>
#include <nasrl/env/vec_env.hpp>

#include <cstdlib>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <utility>
#include <vector>

using nasrl::env::bullet::Walker;
using nasrl::env::bullet::WalkerConfig;
using nasrl::env::bullet::WalkerPose;
using nasrl::env::bullet::WalkerTerrain;
using Spec = Walker::Spec;

namespace {

WalkerConfig flat_still() {
  WalkerConfig config;
  config.terrain_roughness = 0.0;
  config.initial_push = 0.0;
  return config;
}

Walker::Action action_of(double hip_a, double knee_a, double hip_b, double knee_b) {
  Walker::Action a;
  a << hip_a, knee_a, hip_b, knee_b;
  return a;
}

Walker::Action random_action(nasrl::core::Rng& rng) {
  Walker::Action a;
  for (int i = 0; i < Walker::act_dim; ++i) a[i] = rng.uniform(-1.0, 1.0);
  return a;
}

// Hull centre of mass from the pose (the pose reports Box2D's body origin).
std::array<double, 2> hull_com(const WalkerPose& pose) {
  const auto m = nasrl::env::bullet::detail::hull_polygon_moments();
  const double c = std::cos(pose.hull_angle), s = std::sin(pose.hull_angle);
  return {pose.hull_x + c * m.cx - s * m.cz, pose.hull_z + s * m.cx + c * m.cz};
}

long walker_bullet_allocations = 0;
void* counting_walker_alloc(std::size_t size) {
  ++walker_bullet_allocations;
  return std::malloc(size);
}
void forwarding_walker_free(void* memory) {
  std::free(memory);
}

constexpr std::array<double, 4> lower_limits{Spec::hip_lower, Spec::knee_lower, Spec::hip_lower,
                                             Spec::knee_lower};
constexpr std::array<double, 4> upper_limits{Spec::hip_upper, Spec::knee_upper, Spec::hip_upper,
                                             Spec::knee_upper};

}  // namespace

TEST_CASE("walker terrain: flat start pad, seeded gentle slopes, flat when roughness is 0",
          "[walker]") {
  nasrl::core::Rng a{5}, b{5}, c{6}, flat_rng{5};
  const WalkerTerrain t1 = nasrl::env::bullet::make_walker_terrain(a, 1.0);
  const WalkerTerrain t2 = nasrl::env::bullet::make_walker_terrain(b, 1.0);
  const WalkerTerrain t3 = nasrl::env::bullet::make_walker_terrain(c, 1.0);
  const WalkerTerrain flat = nasrl::env::bullet::make_walker_terrain(flat_rng, 0.0);
  REQUIRE(t1.heights.size() == WalkerTerrain::point_count);
  REQUIRE(t1.heights == t2.heights);
  REQUIRE(t1.heights != t3.heights);
  for (int i = 0; i <= WalkerTerrain::start_pad; ++i)
    REQUIRE(t1.heights[std::size_t(i)] == WalkerTerrain::base_height);
  double largest_slope = 0.0;
  for (std::size_t i = 1; i < t1.heights.size(); ++i)
    largest_slope =
        std::max(largest_slope, std::fabs(t1.heights[i] - t1.heights[i - 1]) / WalkerTerrain::step);
  REQUIRE(largest_slope > 0.0);
  REQUIRE(largest_slope < 0.6);  // BipedalWalker's grass: gentle, walkable
  for (double h : flat.heights) REQUIRE(h == WalkerTerrain::base_height);
  // Interpolation between points.
  const double mid = 0.5 * (t1.heights[30] + t1.heights[31]);
  REQUIRE(t1.height_at(30.5 * WalkerTerrain::step) == Approx(mid).margin(1e-12));
  nasrl::core::Rng d{1};
  REQUIRE_THROWS_AS(nasrl::env::bullet::make_walker_terrain(d, -1.0), nasrl::Error);
}

TEST_CASE("walker observation at reset: BipedalWalker layout, feet on the ground", "[walker]") {
  Walker walker{flat_still()};
  const Walker::Observation obs = walker.reset(3);
  REQUIRE(obs[0] == 0.0);  // hull angle
  REQUIRE(obs[1] == 0.0);  // 2 omega / FPS
  REQUIRE(obs[2] == 0.0);  // 0.3 vx (VIEWPORT_W / SCALE) / FPS
  REQUIRE(obs[3] == 0.0);
  REQUIRE(obs[4] == Approx(-Spec::initial_hip));      // leg A hip angle
  REQUIRE(obs[5] == 0.0);                             // hip speed / 4
  REQUIRE(obs[6] == Approx(Spec::knee_upper + 1.0));  // knee angle + 1
  REQUIRE(obs[7] == 0.0);
  REQUIRE(obs[8] == 1.0);  // shin A contact
  REQUIRE(obs[9] == Approx(Spec::initial_hip));
  REQUIRE(obs[11] == Approx(Spec::knee_upper + 1.0));
  REQUIRE(obs[13] == 1.0);
  const WalkerPose pose = walker.pose();
  REQUIRE(pose.hull_x == Approx(Spec::start_x));
  REQUIRE(walker.elapsed_steps() == 0);
}

TEST_CASE("walker observation scaling matches the state it reports", "[walker]") {
  Walker walker{WalkerConfig{}};
  walker.reset(11);
  const double dt = 1.0 / Spec::fps;
  WalkerPose previous = walker.pose();
  double integrated_angle = 0.0, integrated_x = 0.0, integrated_z = 0.0;
  double previous_omega = 0.0, previous_vx = 0.0, previous_vz = 0.0;
  for (int t = 0; t < 40; ++t) {
    const double phase = 0.15 * t;
    const auto step = walker.step(
        action_of(0.4 * std::sin(phase), 0.3 * std::cos(phase), -0.4 * std::sin(phase), -0.3));
    REQUIRE_FALSE(step.terminated);
    const auto& obs = step.observation;
    const WalkerPose now = walker.pose();
    REQUIRE(obs[0] == now.hull_angle);
    REQUIRE(obs[1] == Approx(2.0 * now.hull_angular_velocity / Spec::fps));
    REQUIRE(obs[2] == Approx(0.3 * now.hull_vx * (Spec::viewport_w / Spec::scale) / Spec::fps));
    REQUIRE(obs[3] == Approx(0.3 * now.hull_vz * (Spec::viewport_h / Spec::scale) / Spec::fps));
    for (std::size_t leg = 0; leg < 2; ++leg) {
      const auto base = static_cast<Eigen::Index>(4 + 5 * leg);
      REQUIRE(obs[base + 0] == now.joint_angles[2 * leg]);
      REQUIRE(obs[base + 1] == Approx(now.joint_speeds[2 * leg] / Spec::speed_hip));
      REQUIRE(obs[base + 2] == Approx(now.joint_angles[2 * leg + 1] + 1.0));
      REQUIRE(obs[base + 3] == Approx(now.joint_speeds[2 * leg + 1] / Spec::speed_knee));
      REQUIRE((obs[base + 4] == 0.0 || obs[base + 4] == 1.0));
    }
    // The reported velocities are those of the motion: trapezoid integrals track the positions.
    integrated_angle += 0.5 * dt * (previous_omega + now.hull_angular_velocity);
    integrated_x += 0.5 * dt * (previous_vx + now.hull_vx);
    integrated_z += 0.5 * dt * (previous_vz + now.hull_vz);
    previous_omega = now.hull_angular_velocity;
    previous_vx = now.hull_vx;
    previous_vz = now.hull_vz;
    previous = now;
  }
  const WalkerPose start = [] {
    Walker fresh{WalkerConfig{}};
    fresh.reset(11);
    return fresh.pose();
  }();
  const auto com_start = hull_com(start), com_end = hull_com(previous);
  REQUIRE(std::fabs(previous.hull_angle - start.hull_angle) > 0.02);  // it did move
  CHECK(integrated_angle == Approx(previous.hull_angle - start.hull_angle).margin(0.02));
  CHECK(integrated_x == Approx(com_end[0] - com_start[0]).margin(0.02));
  CHECK(integrated_z == Approx(com_end[1] - com_start[1]).margin(0.02));
}

TEST_CASE("walker with zero action keeps its hull up for more than a second on flat ground",
          "[walker]") {
  Walker walker{flat_still()};
  walker.reset(0);
  const double ground = walker.terrain().height_at(Spec::start_x);
  for (int t = 0; t < 75; ++t) {  // 1.5 s
    const auto step = walker.step(Walker::Action::Zero());
    REQUIRE_FALSE(step.terminated);
    REQUIRE_FALSE(step.info.fell);
    // The hull's lowest vertex is 8 px below its origin: a metre of clearance is "up".
    REQUIRE(walker.pose().hull_z - ground > 1.0);
    REQUIRE(step.observation[8] + step.observation[13] >= 1.0);  // standing on its feet
    for (double torque : step.info.joint_torques) REQUIRE(torque == 0.0);
  }
}

TEST_CASE("walker joint limits hold under maximal motor torque", "[walker]") {
  // A leg held at its limit by the full 80 N m stays within Box2D's 2 degrees of angular slop;
  // a foot landing on a locked joint may push it a little further for a few steps.
  const double static_tolerance = 0.035, impact_tolerance = 0.1;
  const std::array<Walker::Action, 4> pushes{action_of(1, 1, 1, 1), action_of(-1, -1, -1, -1),
                                             action_of(1, -1, -1, 1), action_of(-1, 1, 1, -1)};
  for (const auto& push : pushes) {
    Walker walker{flat_still()};
    walker.reset(1);
    std::array<bool, 4> reached{};
    for (int t = 0; t < 200; ++t) {
      const auto step = walker.step(push);
      const WalkerPose pose = walker.pose();
      for (std::size_t j = 0; j < 4; ++j) {
        INFO("action " << push.transpose() << ", joint " << j << ", step " << t << ", angle "
                       << pose.joint_angles[j] << ", speed " << pose.joint_speeds[j]);
        const double violation = std::fmax(0.0, std::fmax(pose.joint_angles[j] - upper_limits[j],
                                                          lower_limits[j] - pose.joint_angles[j]));
        REQUIRE(violation <= impact_tolerance);
        if (std::fabs(pose.joint_speeds[j]) < 0.05) REQUIRE(violation <= static_tolerance);
        const double pushed_to = push[Eigen::Index(j)] > 0 ? upper_limits[j] : lower_limits[j];
        reached[j] = reached[j] || std::fabs(pose.joint_angles[j] - pushed_to) < static_tolerance;
      }
      if (step.terminated) break;
    }
    for (std::size_t j = 0; j < 4; ++j) REQUIRE(reached[j]);
  }
}

TEST_CASE("walker motors: torque capped at 80 |a|; a motor pushing into a limit saturates",
          "[walker]") {
  Walker walker{flat_still()};
  walker.reset(4);
  nasrl::core::Rng rng{6};
  for (int t = 0; t < 50; ++t) {
    const Walker::Action a = random_action(rng);
    const auto step = walker.step(a);
    for (std::size_t j = 0; j < 4; ++j)
      REQUIRE(std::fabs(step.info.joint_torques[j]) <=
              Spec::motors_torque * std::fabs(a[Eigen::Index(j)]) + 1e-9);
    if (step.terminated) break;
  }
  // The knees start at their upper limit: pushing them further, the motors apply the full cap.
  walker.reset(4);
  const auto step = walker.step(action_of(0.0, 0.5, 0.0, 0.25));
  REQUIRE(step.info.joint_torques[0] == 0.0);
  REQUIRE(step.info.joint_torques[1] == Approx(0.5 * Spec::motors_torque));
  REQUIRE(step.info.joint_torques[2] == 0.0);
  REQUIRE(step.info.joint_torques[3] == Approx(0.25 * Spec::motors_torque));
}

TEST_CASE("walker reward is the change of BipedalWalker's shaping minus the torque cost",
          "[walker]") {
  Walker walker{WalkerConfig{}};
  walker.reset(21);
  nasrl::core::Rng rng{8};
  WalkerPose before = walker.pose();
  int checked = 0;
  for (int t = 0; t < 200; ++t) {
    // Actions beyond [-1, 1] are clipped before they cost anything.
    const Walker::Action a = 1.5 * random_action(rng);
    const auto step = walker.step(a);
    const WalkerPose after = walker.pose();
    if (step.terminated) {
      REQUIRE(step.reward == -100.0);
      break;
    }
    const auto shaping = [](const WalkerPose& p) {
      return 130.0 * p.hull_x / Spec::scale - 5.0 * std::fabs(p.hull_angle);
    };
    const double cost =
        0.00035 * Spec::motors_torque * a.cwiseMax(-1.0).cwiseMin(1.0).cwiseAbs().sum();
    REQUIRE(step.reward == Approx(shaping(after) - shaping(before) - cost).margin(1e-12));
    REQUIRE(step.info.x_distance == Approx(after.hull_x - Spec::start_x).margin(1e-12));
    before = after;
    ++checked;
  }
  REQUIRE(checked > 20);
}

TEST_CASE("walker fall: the hull touching the ground ends the episode with -100", "[walker]") {
  Walker walker{flat_still()};
  walker.reset(2);
  bool fell = false;
  for (int t = 0; t < 300 && !fell; ++t) {
    // Hips driven apart: the hull tips over.
    const auto step = walker.step(action_of(1, -1, -1, 1));
    if (step.terminated) {
      REQUIRE(step.info.fell);
      REQUIRE_FALSE(step.info.physics_diverged);
      REQUIRE(step.reward == -100.0);
      REQUIRE_FALSE(step.truncated);
      fell = true;
    } else {
      REQUIRE_FALSE(step.info.fell);
    }
  }
  REQUIRE(fell);
  REQUIRE_THROWS_AS(walker.step(Walker::Action::Zero()), nasrl::Error);
  walker.reset(2);  // a new episode starts cleanly
  REQUIRE_FALSE(walker.step(Walker::Action::Zero()).terminated);
}

TEST_CASE("walker: same seed gives a bitwise identical trajectory, whatever ran before",
          "[walker]") {
  const auto rollout = [](Walker& walker, std::uint64_t seed) {
    std::vector<double> trace;
    walker.reset(seed);
    nasrl::core::Rng rng{seed + 100};
    for (int t = 0; t < 150; ++t) {
      const auto step = walker.step(random_action(rng));
      trace.insert(trace.end(), step.observation.begin(), step.observation.end());
      trace.push_back(step.reward);
      trace.insert(trace.end(), step.info.joint_torques.begin(), step.info.joint_torques.end());
      if (step.terminated || step.truncated) break;
    }
    return trace;
  };
  Walker first{WalkerConfig{}}, second{WalkerConfig{}};
  const auto a = rollout(first, 7);
  for (std::uint64_t seed : {8, 3, 12}) rollout(second, seed);  // another history in the world
  const auto b = rollout(second, 7);
  REQUIRE(a.size() > 14 * 20);
  REQUIRE(a == b);
  REQUIRE(rollout(second, 9) != a);
}

TEST_CASE("walker rejects NaN and Inf actions and clips the rest", "[walker]") {
  Walker walker{WalkerConfig{}};
  REQUIRE_THROWS_AS(walker.step(Walker::Action::Zero()), nasrl::Error);  // before reset
  walker.reset(1);
  Walker::Action bad = Walker::Action::Zero();
  bad[2] = std::numeric_limits<double>::quiet_NaN();
  REQUIRE_THROWS_AS(walker.step(bad), nasrl::Error);
  bad[2] = std::numeric_limits<double>::infinity();
  REQUIRE_THROWS_AS(walker.step(bad), nasrl::Error);

  Walker clipped{WalkerConfig{}}, unit{WalkerConfig{}};
  clipped.reset(5);
  unit.reset(5);
  for (int t = 0; t < 10; ++t) {
    const auto big = clipped.step(action_of(7, -3, 1.5, -1e9));
    const auto one = unit.step(action_of(1, -1, 1, -1));
    REQUIRE(big.observation == one.observation);
    REQUIRE(big.reward == one.reward);
  }
}

TEST_CASE("walker episodes are truncated at max_episode_steps", "[walker]") {
  WalkerConfig config = flat_still();
  config.max_episode_steps = 30;
  Walker walker{config};
  REQUIRE(walker.max_episode_steps() == 30);
  walker.reset(0);
  for (int t = 1; t <= 30; ++t) {
    const auto step = walker.step(Walker::Action::Zero());
    REQUIRE_FALSE(step.terminated);
    REQUIRE(step.truncated == (t == 30));
  }
  REQUIRE(WalkerConfig{}.max_episode_steps == 1600);
}

TEST_CASE("walker: a non-finite physics state ends the episode, flagged; reset rebuilds",
          "[walker]") {
  WalkerConfig config;
  config.gravity = 1e308;  // finite, but the weight forces overflow
  Walker walker{config};
  walker.reset(1);
  const auto step = walker.step(Walker::Action::Zero());
  REQUIRE(step.terminated);
  REQUIRE(step.info.physics_diverged);
  REQUIRE_FALSE(step.info.fell);
  REQUIRE(step.observation.allFinite());
  REQUIRE(std::isfinite(step.reward));
  REQUIRE_THROWS_AS(walker.step(Walker::Action::Zero()), nasrl::Error);
  const Walker::Observation again = walker.reset(1);
  REQUIRE(again.allFinite());
  REQUIRE(again[8] == 1.0);
}

TEST_CASE("walker configuration is validated", "[walker]") {
  const auto with = [](auto change) {
    WalkerConfig config;
    change(config);
    return config;
  };
  REQUIRE_THROWS_AS(Walker(with([](WalkerConfig& c) { c.physics_substeps = 0; })), nasrl::Error);
  REQUIRE_THROWS_AS(Walker(with([](WalkerConfig& c) { c.gravity = -1; })), nasrl::Error);
  REQUIRE_THROWS_AS(Walker(with([](WalkerConfig& c) { c.ground_friction = std::nan(""); })),
                    nasrl::Error);
  REQUIRE_THROWS_AS(Walker(with([](WalkerConfig& c) { c.terrain_roughness = -0.5; })),
                    nasrl::Error);
  REQUIRE_THROWS_AS(Walker(with([](WalkerConfig& c) { c.max_episode_steps = 0; })), nasrl::Error);
}

TEST_CASE("walkers live in a vector and survive being moved", "[walker]") {
  std::vector<Walker> walkers;
  for (int i = 0; i < 3; ++i) walkers.emplace_back(WalkerConfig{});  // reallocations move them
  for (std::size_t i = 0; i < walkers.size(); ++i) walkers[i].reset(i);
  Walker reference{WalkerConfig{}};
  reference.reset(2);
  Walker moved = std::move(walkers[2]);
  walkers[0] = std::move(moved);
  for (int t = 0; t < 20; ++t) {
    const auto a = walkers[0].step(action_of(0.3, -0.2, 0.1, 0.4));
    const auto b = reference.step(action_of(0.3, -0.2, 0.1, 0.4));
    REQUIRE(a.observation == b.observation);
  }
}

TEST_CASE("walker steps do not allocate once the world's arrays have grown", "[walker]") {
  Walker walker{WalkerConfig{}};
  nasrl::core::Rng rng{4};
  const auto run = [&](int steps) {
    for (int t = 0; t < steps; ++t)
      if (const auto step = walker.step(random_action(rng)); step.terminated || step.truncated)
        return t;
    return steps;
  };
  std::uint64_t seed = 0;
  for (int warm = 0; warm < 1000; warm += run(1000 - warm) + 1) walker.reset(++seed);
  walker.reset(++seed);  // resets allocate (the episode's bodies); steps must not
  btAlignedAllocSetCustom(counting_walker_alloc, forwarding_walker_free);
  walker_bullet_allocations = 0;
  const int stepped = run(100);
  btAlignedAllocSetCustom(nullptr, nullptr);
  REQUIRE(stepped > 50);
  REQUIRE(walker_bullet_allocations == 0);
}

TEST_CASE("walker: an open-loop alternating gait walks forward on flat ground", "[walker]") {
  // A scripted gait found by a small grid search at the default 100 Hz physics (0.72 s period,
  // hips in antiphase at 0.8, knee actions 0.4 +- 0.5 cos: the sign sets the knee motor's
  // direction, the offset its duty cycle); 25 of the 30 neighbouring settings (period 30-40
  // steps, hip amplitude 0.7-0.9) walk forward too. The motors, their signs and the ground
  // friction together move it.
  Walker walker{flat_still()};
  walker.reset(0);
  double distance = 0.0, shaped_reward = 0.0;
  for (int t = 0; t < 300; ++t) {
    const double hip = 0.8 * std::sin(2.0 * std::numbers::pi * t / 36.0),
                 knee = 0.5 * std::cos(2.0 * std::numbers::pi * t / 36.0);
    const Walker::Action a = action_of(hip, 0.4 + knee, -hip, 0.4 - knee);
    const auto step = walker.step(a);
    REQUIRE_FALSE(step.terminated);
    distance = step.info.x_distance;
    shaped_reward += step.reward + 0.00035 * Spec::motors_torque * a.cwiseAbs().sum();
  }
  REQUIRE(distance > 3.0);
  REQUIRE(shaped_reward > 130.0 * 3.0 / Spec::scale - 5.0 * std::fabs(walker.pose().hull_angle));
}

TEST_CASE("VecEnv<Walker> gives identical rollouts on 1 and 2 threads", "[walker][vec_env]") {
  const auto rollout = [](int threads) {
    nasrl::env::VecEnv<Walker> envs(4, 17, threads);
    envs.reset();
    nasrl::core::Rng rng{3};
    std::vector<double> trace;
    int ended = 0;
    Eigen::Matrix<double, Walker::act_dim, Eigen::Dynamic> actions(Walker::act_dim, 4);
    for (int t = 0; t < 400; ++t) {
      for (Eigen::Index i = 0; i < actions.size(); ++i) actions.data()[i] = rng.uniform(-1, 1);
      envs.step(actions);
      trace.insert(trace.end(), envs.observations().data(),
                   envs.observations().data() + envs.observations().size());
      trace.insert(trace.end(), envs.rewards().begin(), envs.rewards().end());
      for (const auto& info : envs.infos())
        trace.insert(trace.end(), info.joint_torques.begin(), info.joint_torques.end());
      for (char done : envs.terminated()) ended += done;
    }
    return std::pair{trace, ended};
  };
  const auto [one, ended_one] = rollout(1);
  const auto [two, ended_two] = rollout(2);
  REQUIRE(one == two);
  REQUIRE(ended_one == ended_two);
  REQUIRE(ended_one > 0);  // auto-resets happened inside the compared rollouts
}
