#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <nasrl/core/rng.hpp>
#include <nasrl/env/bullet/quadrotor.hpp>
#include <nasrl/env/bullet/quadrotor_controller.hpp>
#include <numbers>
#include <vector>

using namespace nasrl;
using env::bullet::crazyflie_cf2x;
using env::bullet::crazyflie_quadswarm;
using env::bullet::Quadrotor;
using env::bullet::QuadrotorConfig;
using env::bullet::Scenario;
using Action = Quadrotor::Action;

namespace {

QuadrotorConfig quiet_static() {
  QuadrotorConfig config = QuadrotorConfig::only(Scenario::static_goal);
  config.thrust_noise = false;
  return config;
}

Eigen::Matrix3d yaw_rotation(double yaw) {
  Eigen::Matrix3d r;
  r << std::cos(yaw), -std::sin(yaw), 0, std::sin(yaw), std::cos(yaw), 0, 0, 0, 1;
  return r;
}

// Action whose command is the normalised thrust `fraction` of each motor.
Action action_for(const Action& fraction) {
  return 2.0 * fraction.array() - 1.0;
}

// Holds the motors settled at `fraction` for one control step from rest at 2 m, level.
Eigen::Vector3d angular_velocity_after_one_step(const Action& fraction) {
  Quadrotor quad(quiet_static());
  quad.reset(1);
  quad.set_state({0, 0, 2}, Eigen::Vector3d::Zero(), Eigen::Matrix3d::Identity(),
                 Eigen::Vector3d::Zero());
  quad.set_motor_thrusts(fraction);
  quad.step(action_for(fraction));
  return quad.body_angular_velocity();
}

}  // namespace

TEST_CASE("quadrotor presets carry the QuadSwarm and cf2x parameters", "[env][quadrotor]") {
  const auto qs = crazyflie_quadswarm();
  CHECK(qs.mass == 0.028);
  CHECK(qs.inertia == Eigen::Vector3d(1.3669e-5, 1.4357e-5, 2.6562e-5));
  CHECK(qs.motor_positions[0] == Eigen::Vector3d(0.0325, -0.0325, -0.00343));
  CHECK(qs.motor_positions[3] == Eigen::Vector3d(0.0325, 0.0325, -0.00343));
  CHECK(qs.thrust_to_weight == 1.9);
  CHECK(qs.torque_to_thrust == 0.006);
  CHECK(qs.max_motor_thrust() == Approx(9.81 * 0.028 * 1.9 / 4));
  const auto cf = crazyflie_cf2x();
  CHECK(cf.mass == 0.027);
  CHECK(cf.motor_positions[1].head<2>().norm() == Approx(0.0397));
  CHECK(cf.torque_to_thrust == Approx(7.94e-12 / 3.16e-10));
  CHECK(cf.thrust_to_weight == 2.25);
  CHECK(Quadrotor().max_episode_steps() == 1500);
}

TEST_CASE("with zero thrust the quadrotor falls at g for the first 0.1 s", "[env][quadrotor]") {
  Quadrotor quad(quiet_static());
  quad.reset(3);
  quad.set_state({1, -1, 3}, Eigen::Vector3d::Zero(), yaw_rotation(0.7), Eigen::Vector3d::Zero());
  double previous_vz = 0.0;
  for (int t = 1; t <= 10; ++t) {
    const auto step = quad.step(Action::Constant(-1.0));
    REQUIRE_FALSE(step.info.on_floor);
    const double acceleration = (quad.velocity().z() - previous_vz) / Quadrotor::control_dt;
    REQUIRE(acceleration == Approx(-9.81).epsilon(1e-9));
    previous_vz = quad.velocity().z();
    REQUIRE(quad.motor_thrusts().isZero());
  }
  CHECK(quad.velocity().head<2>().norm() < 1e-12);
  CHECK(quad.position().z() == Approx(3.0 - 0.5 * 9.81 * 0.1 * 0.1).epsilon(0.01));
  CHECK((quad.rotation() - yaw_rotation(0.7)).norm() < 1e-12);
}

TEST_CASE("equal hover thrusts keep the quadrotor within 1 cm for 1 s", "[env][quadrotor]") {
  for (const auto& dynamics : {crazyflie_quadswarm(), crazyflie_cf2x()}) {
    QuadrotorConfig config = quiet_static();
    config.dynamics = dynamics;
    Quadrotor quad(config);
    quad.reset(5);
    const Eigen::Vector3d start(0.5, 0.2, 1.5);
    quad.set_state(start, Eigen::Vector3d::Zero(), yaw_rotation(-1.2), Eigen::Vector3d::Zero());
    quad.set_motor_thrusts(Action::Constant(dynamics.hover_command()));
    double worst = 0.0;
    for (int t = 0; t < 100; ++t) {
      quad.step(quad.hover_action());
      worst = std::max(worst, (quad.position() - start).norm());
    }
    CHECK(worst < 0.01);
    CHECK(quad.motor_thrusts().sum() == Approx(dynamics.mass * dynamics.gravity).epsilon(1e-12));
  }
}

TEST_CASE("a thrust difference produces the roll and pitch rate of its torque",
          "[env][quadrotor]") {
  const auto d = crazyflie_quadswarm();
  const double hover = d.hover_command();
  const double delta = 0.05;
  const double arm = 0.0325;
  const double thrust_difference = 2 * delta * d.max_motor_thrust();  // F_high - F_low
  // Motor 0 (front right) up, motor 2 (back left) down: tau_x = -arm dF, tau_y = -arm dF.
  const Eigen::Vector3d diagonal =
      angular_velocity_after_one_step(Action(hover + delta, hover, hover - delta, hover));
  CHECK(diagonal.x() < 0);
  CHECK(diagonal.y() < 0);
  CHECK(diagonal.x() ==
        Approx(-arm * thrust_difference / d.inertia.x() * Quadrotor::control_dt).epsilon(0.02));
  CHECK(diagonal.y() ==
        Approx(-arm * thrust_difference / d.inertia.y() * Quadrotor::control_dt).epsilon(0.02));
  CHECK(std::abs(diagonal.z()) < 1e-3 * std::abs(diagonal.x()));  // both are CCW: no net yaw
  // Left side (motors 2, 3) stronger: positive roll rate about +x, no pitch.
  const Eigen::Vector3d left = angular_velocity_after_one_step(
      Action(hover - delta, hover - delta, hover + delta, hover + delta));
  CHECK(left.x() > 0);
  CHECK(std::abs(left.y()) < 1e-3 * left.x());
  // Front (motors 0, 3) stronger: nose up, i.e. negative rate about +y (x forward, z up).
  const Eigen::Vector3d front = angular_velocity_after_one_step(
      Action(hover + delta, hover - delta, hover - delta, hover + delta));
  CHECK(front.y() < 0);
  CHECK(std::abs(front.x()) < 1e-3 * -front.y());
}

TEST_CASE("yaw torque follows the propeller spin directions", "[env][quadrotor]") {
  const auto d = crazyflie_quadswarm();
  const double hover = d.hover_command();
  const double delta = 0.05;
  // Clockwise motors 1 and 3 stronger: their drag torque turns the body counter-clockwise (+z).
  const Eigen::Vector3d ccw = angular_velocity_after_one_step(
      Action(hover - delta, hover + delta, hover - delta, hover + delta));
  CHECK(ccw.z() > 0);
  const double yaw_torque = d.torque_to_thrust * 4 * delta * d.max_motor_thrust();
  CHECK(ccw.z() == Approx(yaw_torque / d.inertia.z() * Quadrotor::control_dt).epsilon(0.02));
  CHECK(ccw.head<2>().norm() < 1e-6 * ccw.z());
  const Eigen::Vector3d cw = angular_velocity_after_one_step(
      Action(hover + delta, hover - delta, hover + delta, hover - delta));
  CHECK(cw.z() == Approx(-ccw.z()).epsilon(1e-9));
}

TEST_CASE("motor lag filters the square root of the command", "[env][quadrotor]") {
  Quadrotor quad(quiet_static());
  quad.reset(2);
  const auto d = crazyflie_quadswarm();
  const double alpha = 4 * Quadrotor::physics_dt / 0.15;
  quad.step(Action::Constant(1.0));                   // command 1 from stopped motors
  const double root = 1 - (1 - alpha) * (1 - alpha);  // after two substeps
  CHECK(quad.motor_thrusts()[0] == Approx(d.max_motor_thrust() * root * root).epsilon(1e-12));
  for (int t = 0; t < 100; ++t) quad.step(Action::Constant(0.0));  // settle at command 0.5
  CHECK(quad.motor_thrusts()[2] == Approx(0.5 * d.max_motor_thrust()).epsilon(1e-9));
}

TEST_CASE("observation layout: pos - goal, world velocity, R row-major, body rates",
          "[env][quadrotor]") {
  Quadrotor quad(quiet_static());
  quad.reset(4);
  const Eigen::Matrix3d rotation = yaw_rotation(std::numbers::pi / 2);
  quad.set_state({1, 2, 3}, {0.1, -0.2, 0.3}, rotation, {1, 0, 0});
  CHECK((quad.body_angular_velocity() - Eigen::Vector3d(1, 0, 0)).norm() < 1e-12);
  // The nose points along world +y, so the body roll rate is a world rotation about +y: after
  // 10 ms the body z axis tilts towards world +x, the nose stays put (motors off: no torque).
  Quadrotor tumbling(quiet_static());
  tumbling.reset(4);
  tumbling.set_state({0, 0, 5}, Eigen::Vector3d::Zero(), rotation, {1, 0, 0});
  tumbling.step(Action::Constant(-1.0));
  CHECK(tumbling.rotation()(0, 2) == Approx(std::sin(0.01)).epsilon(1e-6));
  CHECK((tumbling.rotation().col(0) - Eigen::Vector3d(0, 1, 0)).norm() < 1e-12);
  quad.set_goal({0.5, 0.5, 2});
  const auto step = quad.step(Action::Constant(0.0));
  const auto& obs = step.observation;
  CHECK((obs.segment<3>(0) - (quad.position() - Eigen::Vector3d(0.5, 0.5, 2))).norm() < 1e-15);
  CHECK((obs.segment<3>(3) - quad.velocity()).norm() < 1e-15);
  const Eigen::Matrix3d R = quad.rotation();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) CHECK(obs[6 + 3 * r + c] == R(r, c));
  CHECK((obs.segment<3>(15) - quad.body_angular_velocity()).norm() < 1e-15);
  CHECK(step.info.distance_to_goal == Approx(obs.head<3>().norm()));
}

TEST_CASE("the reward is QuadSwarm's weighted cost times the physics step", "[env][quadrotor]") {
  Quadrotor quad(quiet_static());
  quad.reset(8);
  const Eigen::Vector3d start(0, 0, 2);
  quad.set_state(start, Eigen::Vector3d::Zero(), Eigen::Matrix3d::Identity(),
                 Eigen::Vector3d::Zero());
  quad.set_goal({0, 0, 3});
  quad.set_motor_thrusts(Action::Constant(crazyflie_quadswarm().hover_command()));
  const Action hover = quad.hover_action();
  const auto step = quad.step(hover);
  // Hovering level and still, 1 m below the goal: cost = 1 + 0.05 |a| + 0 + (-1) + 0.
  CHECK(step.reward == Approx(-0.005 * (1.0 + 0.05 * hover.norm() - 1.0)).epsilon(1e-9));
}

TEST_CASE("hitting the floor sets crashed; the episode goes on", "[env][quadrotor]") {
  Quadrotor quad(quiet_static());
  quad.reset(6);
  quad.set_state({0, 0, 0.5}, Eigen::Vector3d::Zero(), Eigen::Matrix3d::Identity(),
                 Eigen::Vector3d::Zero());
  bool crashed = false;
  int steps_to_crash = 0;
  while (!crashed && steps_to_crash < 100) {
    const auto step = quad.step(Action::Constant(-1.0));
    REQUIRE_FALSE(step.terminated);
    crashed = step.info.crashed;
    ++steps_to_crash;
  }
  REQUIRE(crashed);
  CHECK(steps_to_crash == Approx(std::sqrt(2 * 0.49 / 9.81) / Quadrotor::control_dt).margin(2));
  env::Step<Quadrotor::obs_dim, Quadrotor::Info> last;
  for (int t = 0; t < 100; ++t) last = quad.step(Action::Constant(-1.0));
  CHECK(last.info.on_floor);
  CHECK(last.info.crashed);
  CHECK_FALSE(last.terminated);
  CHECK(quad.position().z() == Approx(0.01).margin(2e-3));  // resting on its 1 cm half height
  CHECK(quad.velocity().norm() < 1e-2);
  // on the floor: crash cost 1 and orientation cost 1 on top of the distance to the goal
  CHECK(last.reward < -0.005 * 2.0);
  // Full thrust lifts it off again; `crashed` stays latched for the episode.
  for (int t = 0; t < 50; ++t) last = quad.step(Action::Constant(1.0));
  CHECK_FALSE(last.info.on_floor);
  CHECK(last.info.crashed);
  CHECK(quad.position().z() > 0.1);

  QuadrotorConfig ending = quiet_static();
  ending.end_episode_on_crash = true;
  Quadrotor strict(ending);
  strict.reset(6);
  strict.set_state({0, 0, 0.2}, Eigen::Vector3d::Zero(), Eigen::Matrix3d::Identity(),
                   Eigen::Vector3d::Zero());
  bool terminated = false;
  for (int t = 0; t < 100 && !terminated; ++t)
    terminated = strict.step(Action::Constant(-1.0)).terminated;
  CHECK(terminated);
}

TEST_CASE("walls and ceiling clamp the position and cancel the outward velocity",
          "[env][quadrotor]") {
  Quadrotor quad(quiet_static());
  quad.reset(7);
  quad.set_state({4.99, 0, 9.99}, {3, 0, 3}, Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero());
  quad.step(Action::Constant(1.0));
  CHECK(quad.position().x() == 5.0);
  CHECK(quad.position().z() <= 10.0);
  CHECK(quad.velocity().x() == 0.0);
}

TEST_CASE("same seed gives the same trajectory, another seed another one", "[env][quadrotor]") {
  QuadrotorConfig config;  // noise on, scenario mixture
  config.sensor_noise.position = 0.005;
  Quadrotor a(config), b(config), c(config);
  core::Rng policy_a(11), policy_b(11), policy_c(11);
  REQUIRE(a.reset(77) == b.reset(77));
  REQUIRE(a.reset(77) != c.reset(78));
  b.reset(77);
  for (int t = 0; t < 300; ++t) {
    Action action;
    for (int k = 0; k < 4; ++k) action[k] = policy_a.uniform(-1, 1);
    for (int k = 0; k < 4; ++k) policy_b.uniform(-1, 1);
    const auto sa = a.step(action);
    const auto sb = b.step(action);
    REQUIRE(sa.observation == sb.observation);
    REQUIRE(sa.reward == sb.reward);
    REQUIRE(sa.info.crashed == sb.info.crashed);
  }
  // a rerun after other episodes reproduces it too
  a.reset(5);
  a.step(Action::Constant(0.3));
  REQUIRE(a.reset(77) == b.reset(77));
  for (int t = 0; t < 20; ++t)
    REQUIRE(a.step(Action::Constant(0.2)).observation == b.step(Action::Constant(0.2)).observation);
}

TEST_CASE("NaN and Inf actions are rejected, out-of-range actions clipped", "[env][quadrotor]") {
  Quadrotor quad(quiet_static());
  quad.reset(1);
  Action bad = Action::Zero();
  bad[2] = std::nan("");
  CHECK_THROWS_WITH(quad.step(bad), Catch::Contains("action[2]") && Catch::Contains("finite"));
  bad[2] = INFINITY;
  CHECK_THROWS_AS(quad.step(bad), nasrl::Error);
  Quadrotor p(quiet_static()), q(quiet_static());
  p.reset(9);
  q.reset(9);
  CHECK(p.step(Action::Constant(5.0)).observation == q.step(Action::Constant(1.0)).observation);
}

TEST_CASE("a non-finite physics state ends the episode and the next reset is clean",
          "[env][quadrotor]") {
  Quadrotor quad(quiet_static());
  quad.reset(12);
  // A finite but absurd spin: Bullet's gyroscopic term overflows to Inf/NaN.
  quad.set_state({0, 0, 2}, Eigen::Vector3d::Zero(), Eigen::Matrix3d::Identity(),
                 {1e200, 1e200, 0});
  const auto step = quad.step(Action::Zero());
  CHECK(step.terminated);
  CHECK(step.info.physics_diverged);
  CHECK(step.observation.allFinite());
  CHECK(std::isfinite(step.reward));
  CHECK_THROWS_WITH(quad.step(Action::Zero()), Catch::Contains("reset"));
  Quadrotor fresh(quiet_static());
  REQUIRE(quad.reset(13) == fresh.reset(13));
  for (int t = 0; t < 50; ++t) {
    const auto s1 = quad.step(Action::Constant(0.1));
    const auto s2 = fresh.step(Action::Constant(0.1));
    REQUIRE(s1.observation == s2.observation);
    REQUIRE_FALSE(s1.info.physics_diverged);
  }
  CHECK_THROWS_WITH(quad.set_state({0, 0, NAN}, Eigen::Vector3d::Zero(),
                                   Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero()),
                    Catch::Contains("non-finite"));
  CHECK_THROWS_WITH(quad.set_state({0, 0, 1}, Eigen::Vector3d::Zero(),
                                   2 * Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero()),
                    Catch::Contains("rotation"));
}

TEST_CASE("resets start level, still, above 0.75 m and within 2 m of the goal",
          "[env][quadrotor]") {
  Quadrotor quad;
  std::vector<double> yaws;
  for (std::uint64_t seed = 0; seed < 100; ++seed) {
    const auto obs = quad.reset(seed);
    REQUIRE(quad.position().z() >= 0.75);
    REQUIRE(obs.head<3>().cwiseAbs().maxCoeff() <= 2.0 + 1e-12);
    REQUIRE(quad.velocity().isZero());
    REQUIRE(quad.body_angular_velocity().isZero());
    REQUIRE(quad.rotation()(2, 2) == Approx(1.0));
    yaws.push_back(std::atan2(quad.rotation()(1, 0), quad.rotation()(0, 0)));
  }
  CHECK(*std::max_element(yaws.begin(), yaws.end()) > 2.5);
  CHECK(*std::min_element(yaws.begin(), yaws.end()) < -2.5);
}

TEST_CASE("scenarios move the goal as specified", "[env][quadrotor]") {
  auto goals_of = [](Scenario scenario, std::uint64_t seed) {
    QuadrotorConfig config = QuadrotorConfig::only(scenario);
    Quadrotor quad(config);
    quad.reset(seed);
    std::vector<Eigen::Vector3d> goals{quad.goal()};
    for (int t = 0; t < quad.max_episode_steps(); ++t) {
      const auto step = quad.step(Action::Zero());
      REQUIRE(step.info.scenario == scenario);
      goals.push_back(quad.goal());
    }
    return goals;
  };
  const env::bullet::GoalRegion region;
  auto in_region = [&](const Eigen::Vector3d& g) {
    return (g.array() >= region.low.array() - 1e-12).all() &&
           (g.array() <= region.high.array() + 1e-12).all();
  };
  for (std::uint64_t seed : {1, 2, 3}) {
    const auto fixed = goals_of(Scenario::static_goal, seed);
    for (const auto& g : fixed) REQUIRE(g == fixed.front());

    const auto jumping = goals_of(Scenario::dynamic_goal, seed);
    std::vector<int> jumps;
    for (std::size_t t = 1; t < jumping.size(); ++t)
      if (jumping[t] != jumping[t - 1]) jumps.push_back(static_cast<int>(t));
    REQUIRE(jumps.size() >= 2);  // 15 s with a jump every 4 to 6 s
    REQUIRE(jumps.size() <= 3);
    REQUIRE(jumps.front() >= 400);
    REQUIRE(jumps.front() <= 601);
    for (std::size_t k = 1; k < jumps.size(); ++k) {
      REQUIRE(jumps[k] - jumps[k - 1] >= 399);
      REQUIRE(jumps[k] - jumps[k - 1] <= 601);
    }
    for (const auto& g : jumping) REQUIRE(in_region(g));

    for (Scenario smooth : {Scenario::lissajous, Scenario::bezier}) {
      const auto path = goals_of(smooth, seed);
      double largest_step = 0.0, travelled = 0.0;
      for (std::size_t t = 1; t < path.size(); ++t) {
        largest_step = std::max(largest_step, (path[t] - path[t - 1]).norm());
        travelled += (path[t] - path[t - 1]).norm();
        REQUIRE(in_region(path[t]));
      }
      CHECK(largest_step < 0.1);  // continuous: < 10 m/s
      CHECK(travelled > 1.0);     // and moving
    }
  }
}

TEST_CASE("the scenario mixture follows its weights", "[env][quadrotor]") {
  QuadrotorConfig config;
  config.scenario_weights = {2.0, 0.0, 1.0, 1.0};
  Quadrotor quad(config);
  std::array<int, 4> counts{};
  for (std::uint64_t seed = 0; seed < 400; ++seed) {
    quad.reset(seed);
    ++counts[static_cast<std::size_t>(quad.scenario())];
  }
  CHECK(counts[1] == 0);
  CHECK(counts[0] == Approx(200).margin(40));
  CHECK(counts[2] == Approx(100).margin(35));
  CHECK(counts[3] == Approx(100).margin(35));
  QuadrotorConfig none;
  none.scenario_weights.fill(0.0);
  CHECK_THROWS_WITH(Quadrotor(none), Catch::Contains("scenario weights"));
  CHECK(env::bullet::parse_scenario("bezier") == Scenario::bezier);
  CHECK_THROWS_WITH(env::bullet::parse_scenario("circle"), Catch::Contains("'circle'"));
}

TEST_CASE("spawn settings that leave no spawn range are refused by name", "[env][quadrotor]") {
  QuadrotorConfig high = quiet_static();
  high.min_spawn_height = 20.0;  // above the room: the spawn clamp would have no range
  CHECK_THROWS_WITH(Quadrotor(high), Catch::Contains("min_spawn_height = 20") &&
                                         Catch::Contains("min_spawn_height <= 9.5"));
  QuadrotorConfig endless = quiet_static();
  endless.spawn_box = std::numeric_limits<double>::infinity();
  CHECK_THROWS_WITH(Quadrotor(endless), Catch::Contains("spawn_box = inf"));
  QuadrotorConfig top = quiet_static();
  top.min_spawn_height = Quadrotor::highest_spawn;
  Quadrotor quad(top);
  CHECK(quad.reset(3).allFinite());
}

TEST_CASE("episodes are truncated after episode_seconds", "[env][quadrotor]") {
  QuadrotorConfig config = quiet_static();
  config.episode_seconds = 0.5;
  Quadrotor quad(config);
  quad.reset(1);
  REQUIRE(quad.max_episode_steps() == 50);
  for (int t = 1; t <= 50; ++t) REQUIRE(quad.step(quad.hover_action()).truncated == (t == 50));
}

TEST_CASE("the scripted controller flies every scenario without crashing", "[env][quadrotor]") {
  for (const auto& dynamics : {crazyflie_quadswarm(), crazyflie_cf2x()}) {
    for (Scenario scenario : env::bullet::all_scenarios) {
      QuadrotorConfig config = QuadrotorConfig::only(scenario);  // thrust noise on
      config.dynamics = dynamics;
      Quadrotor quad(config);
      const env::bullet::HoverController controller(dynamics);
      for (std::uint64_t seed : {1, 2}) {
        auto obs = quad.reset(seed);
        env::Step<Quadrotor::obs_dim, Quadrotor::Info> step;
        for (int t = 0; t < quad.max_episode_steps(); ++t) {
          step = quad.step(controller.action(obs));
          obs = step.observation;
        }
        CHECK_FALSE(step.info.crashed);
        CHECK(step.truncated);
        if (scenario == Scenario::static_goal) CHECK(step.info.distance_to_goal < 0.15);
        CHECK(step.info.mean_distance_to_goal < 1.5);
      }
    }
  }
}

TEST_CASE("sensor noise perturbs the observation, never the state or the reward",
          "[env][quadrotor]") {
  QuadrotorConfig noisy = quiet_static();
  noisy.sensor_noise = {.position = 0.01, .velocity = 0.02, .angular_velocity = 0.05};
  Quadrotor clean_quad(quiet_static()), noisy_quad(noisy);
  clean_quad.reset(21);
  noisy_quad.reset(21);
  double squared_error = 0.0;
  const int steps = 400;
  for (int t = 0; t < steps; ++t) {
    const Action action = Action::Constant(0.06);
    const auto a = clean_quad.step(action);
    const auto b = noisy_quad.step(action);
    REQUIRE(a.reward == b.reward);
    REQUIRE(clean_quad.position() == noisy_quad.position());
    REQUIRE(b.observation.segment<9>(6) == a.observation.segment<9>(6));  // rotation: no noise
    squared_error += (b.observation.head<3>() - a.observation.head<3>()).squaredNorm();
  }
  CHECK(std::sqrt(squared_error / (3 * steps)) == Approx(0.01).epsilon(0.15));
}

TEST_CASE("fast crashes stop at the floor instead of sinking into it", "[env][quadrotor]") {
  for (double speed : {5.0, 10.0, 20.0}) {
    Quadrotor quad(quiet_static());
    quad.reset(3);
    quad.set_state({0, 0, 0.5}, {1, 0, -speed}, Eigen::Matrix3d::Identity(),
                   Eigen::Vector3d::Zero());
    double lowest = 1.0;
    for (int t = 0; t < 100; ++t) {
      quad.step(Action::Constant(-1.0));
      lowest = std::min(lowest, quad.position().z());
    }
    INFO("impact at " << speed << " m/s");
    CHECK(lowest > -0.03);  // the centre 1 cm above the box's bottom face: < 4 cm penetration
    CHECK(quad.position().z() == Approx(0.01).margin(2e-3));
    CHECK(quad.crashed());
  }
}

TEST_CASE("a torque-free spin off the principal axes precesses as Euler's equations say",
          "[env][quadrotor]") {
  const auto d = crazyflie_quadswarm();
  Quadrotor quad(quiet_static());
  quad.reset(2);
  const Eigen::Vector3d omega(5, 0, 10);
  quad.set_state({0, 0, 5}, Eigen::Vector3d::Zero(), Eigen::Matrix3d::Identity(), omega);
  quad.step(Action::Constant(-1.0));  // motors stopped: no torque
  // dw_y/dt = w_x w_z (I_z - I_x) / I_y
  const double expected_rate =
      omega.x() * omega.z() * (d.inertia.z() - d.inertia.x()) / d.inertia.y();
  CHECK(quad.body_angular_velocity().y() ==
        Approx(expected_rate * Quadrotor::control_dt).epsilon(0.03));
  // and the rotational kinetic energy is conserved
  const Eigen::Vector3d after = quad.body_angular_velocity();
  const double energy_before = omega.cwiseAbs2().dot(d.inertia);
  const double energy_after = after.cwiseAbs2().dot(d.inertia);
  CHECK(energy_after == Approx(energy_before).epsilon(0.01));
}
