#include <catch2/catch.hpp>
#include <nasrl/core/checkpoint.hpp>
#include <nasrl/core/error.hpp>
#include <nasrl/env/bullet/quadrotor_error_integral.hpp>
#include <nasrl/env/vec_env.hpp>

#include <Eigen/Core>

#include <limits>

using nasrl::env::bullet::Quadrotor;
using nasrl::env::bullet::QuadrotorWithErrorIntegral;
using Action = Quadrotor::Action;

static_assert(nasrl::env::SnapshotEnv<QuadrotorWithErrorIntegral>);
static_assert(QuadrotorWithErrorIntegral::obs_dim == Quadrotor::obs_dim + 3);

TEST_CASE("the observation is the quadrotor's, then the clipped integral of its position error",
          "[env][quadrotor][error_integral]") {
  QuadrotorWithErrorIntegral env;
  Quadrotor reference;
  const auto first = env.reset(5);
  CHECK(first.head<18>() == reference.reset(5));
  CHECK(first.tail<3>().isZero());
  Eigen::Vector3d integral = Eigen::Vector3d::Zero();
  for (int t = 0; t < 150; ++t) {  // hovering thrust, then a climb: errors on both sides
    const Action action = Action::Constant(t < 100 ? -0.05 : 0.4);
    const auto step = env.step(action);
    const auto expected = reference.step(action);
    REQUIRE(step.observation.head<18>() == expected.observation);
    CHECK(step.reward == expected.reward);
    for (int k = 0; k < 3; ++k) {  // the rule written out, entry by entry
      const double error = std::clamp(expected.observation[k], -0.25, 0.25);
      integral[k] = std::clamp(integral[k] + 0.01 * error, -0.25, 0.25);
    }
    REQUIRE(step.observation.tail<3>().isApprox(integral, 1e-15));
  }
  CHECK(env.error_integral().cwiseAbs().maxCoeff() > 0.05);
  CHECK(env.reset(5).tail<3>().isZero());
}

TEST_CASE("the integral stops at its clip however long the error lasts",
          "[env][quadrotor][error_integral]") {
  Eigen::Vector3d integral = Eigen::Vector3d::Zero();
  const Eigen::Vector3d error(3.0, -0.1, -7.0);
  for (int t = 0; t < 2000; ++t) integral = QuadrotorWithErrorIntegral::integrated(integral, error);
  CHECK(integral[0] == 0.25);
  CHECK(integral[1] == -0.25);
  CHECK(integral[2] == -0.25);
  // From the clip it moves back at once: no wind-up beyond it.
  integral = QuadrotorWithErrorIntegral::integrated(integral, Eigen::Vector3d(-1.0, 1.0, 0.0));
  CHECK(integral[0] == Approx(0.25 - 0.0025));
  CHECK(integral[1] == Approx(-0.25 + 0.0025));
}

TEST_CASE("a refused action leaves the integral as it was", "[env][quadrotor][error_integral]") {
  QuadrotorWithErrorIntegral env;
  env.reset(2);
  for (int t = 0; t < 20; ++t) env.step(Action::Constant(-1.0));
  const Eigen::Vector3d before = env.error_integral();
  CHECK_THROWS_AS(env.step(Action::Constant(std::numeric_limits<double>::quiet_NaN())),
                  nasrl::Error);
  CHECK(env.error_integral() == before);
}

TEST_CASE("a snapshot restores the integral with the flight, and a bad one changes nothing",
          "[env][quadrotor][error_integral]") {
  QuadrotorWithErrorIntegral env;
  env.reset(3);
  for (int t = 0; t < 40; ++t) env.step(Action::Constant(0.1));
  nasrl::core::CheckpointWriter writer;
  env.save_state(writer, "env");
  const auto image = writer.image();
  const auto expected = env.step(Action::Constant(-0.2));

  QuadrotorWithErrorIntegral restored;
  restored.reset(99);
  const nasrl::core::CheckpointReader reader(image, "snapshot");
  restored.load_state(reader, "env");
  const auto step = restored.step(Action::Constant(-0.2));
  CHECK(step.observation == expected.observation);
  CHECK(step.reward == expected.reward);

  nasrl::core::CheckpointWriter bad;  // a valid flight with an integral beyond the clip
  env.quadrotor().save_state(bad, "env/quadrotor");
  bad.add_matrix("env/error_integral", Eigen::Vector3d(0.0, 0.5, 0.0));
  QuadrotorWithErrorIntegral target, twin;
  target.reset(11);
  twin.reset(11);
  const nasrl::core::CheckpointReader bad_reader(bad.image(), "bad");
  CHECK_THROWS_WITH(target.load_state(bad_reader, "env"),
                    Catch::Contains("error_integral'[1] = 0.5"));
  CHECK(target.step(Action::Constant(0.3)).observation ==
        twin.step(Action::Constant(0.3)).observation);
}

TEST_CASE("a vector of them steps like any environment", "[env][quadrotor][error_integral]") {
  nasrl::env::VecEnv<QuadrotorWithErrorIntegral> envs(4, 1, 2);
  CHECK(envs.reset().rows() == 21);
  CHECK(envs.observations().bottomRows(3).isZero());
  const Eigen::MatrixXd motors_off = Eigen::MatrixXd::Constant(4, 4, -1.0);
  for (int t = 0; t < 300; ++t) envs.step(motors_off);  // 3 s: on the floor, below the goal
  for (int i = 0; i < 4; ++i) CHECK(envs.env(i).error_integral().z() < 0.0);
}

using nasrl::env::bullet::QuadrotorWithGoalShift;
static_assert(nasrl::env::SnapshotEnv<QuadrotorWithGoalShift>);
static_assert(QuadrotorWithGoalShift::obs_dim == Quadrotor::obs_dim);

TEST_CASE("the goal shift moves the observed error by half the integral, up to 0.5 m",
          "[env][quadrotor][error_integral]") {
  QuadrotorWithGoalShift env;
  Quadrotor reference;
  CHECK(env.reset(5) == reference.reset(5));
  Eigen::Vector3d integral = Eigen::Vector3d::Zero();
  for (int t = 0; t < 600; ++t) {  // motors off: 6 s falling, then on the floor below the goal
    const Action action = Action::Constant(-1.0);
    const auto step = env.step(action);
    const auto expected = reference.step(action);
    for (int k = 0; k < 3; ++k) {  // the rule written out, entry by entry
      const double error = std::clamp(expected.observation[k], -0.25, 0.25);
      integral[k] = std::clamp(integral[k] + 0.01 * error, -1.0, 1.0);
    }
    REQUIRE(step.observation.tail<15>() == expected.observation.tail<15>());
    REQUIRE(step.observation.head<3>().isApprox(expected.observation.head<3>() + 0.5 * integral,
                                                1e-15));
    CHECK(step.reward == expected.reward);
  }
  // Seconds of a height error beyond the clip: the integral at its bound, the shift 0.5 m.
  CHECK(env.error_integral().z() == -1.0);
  CHECK(env.reset(5) == reference.reset(5));
}

TEST_CASE("the goal shift keeps the plain quadrotor's observation until an error lasts",
          "[env][quadrotor][error_integral]") {
  nasrl::env::VecEnv<QuadrotorWithGoalShift> shifted(3, 7, 1);
  nasrl::env::VecEnv<Quadrotor> plain(3, 7, 1);
  CHECK(shifted.reset() == plain.reset());
  const Eigen::MatrixXd hover = Eigen::MatrixXd::Constant(4, 3, -0.05);
  shifted.step(hover);
  plain.step(hover);
  // After one step the shift is at most 0.5 * 0.01 s * 0.25 m.
  CHECK((shifted.observations() - plain.observations()).cwiseAbs().maxCoeff() <= 0.00125 + 1e-15);
}
