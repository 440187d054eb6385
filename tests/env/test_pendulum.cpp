#include <catch2/catch.hpp>
#include <cmath>
#include <nasrl/env/pendulum.hpp>
#include <numbers>

using nasrl::env::Pendulum;
using Action = Pendulum::Action;

namespace {
// Reference values computed by hand with Gymnasium's Pendulum-v1 update (g = 10, m = l = 1,
// dt = 0.05): theta_dot' = clip(theta_dot + (15 sin theta + 3 u) dt, -8, 8),
// theta' = theta + theta_dot' dt, reward = -(normalize(theta)^2 + 0.1 theta_dot^2 + 0.001 u^2).
struct HandStep {
  double theta, theta_dot, action, next_theta, next_theta_dot, reward;
};
}  // namespace

TEST_CASE("pendulum matches hand-computed Pendulum-v1 steps", "[env][pendulum]") {
  const HandStep cases[] = {
      {0.5, 0.2, 0.25, 0.5317284576976576, 0.6345691539531522, -0.25425},
      // speed clipped to max_speed = 8
      {std::numbers::pi / 2, 7.9, 1.0, 1.9707963267948965, 8.0, -8.71240110027234},
      // angle normalised to 4 - 2 pi in the cost, negative full torque
      {4.0, -1.0, -1.0, 3.9066199064259526, -1.8676018714809461, -5.31693514692074},
  };
  for (const auto& c : cases) {
    Pendulum pendulum;
    pendulum.reset(1);
    pendulum.set_state(c.theta, c.theta_dot);
    const auto step = pendulum.step(Action::Constant(c.action));
    CHECK(pendulum.theta() == Approx(c.next_theta).epsilon(1e-14));
    CHECK(pendulum.theta_dot() == Approx(c.next_theta_dot).epsilon(1e-14));
    CHECK(step.reward == Approx(c.reward).epsilon(1e-14));
    CHECK(step.observation[0] == Approx(std::cos(c.next_theta)).epsilon(1e-14));
    CHECK(step.observation[1] == Approx(std::sin(c.next_theta)).epsilon(1e-14));
    CHECK(step.observation[2] == Approx(c.next_theta_dot).epsilon(1e-14));
    CHECK_FALSE(step.terminated);
    CHECK_FALSE(step.truncated);
  }
}

TEST_CASE("pendulum clips actions to [-1, 1] and rejects NaN", "[env][pendulum]") {
  Pendulum clipped, saturated;
  clipped.reset(3);
  saturated.reset(3);
  const auto a = clipped.step(Action::Constant(7.0));
  const auto b = saturated.step(Action::Constant(1.0));
  CHECK(a.observation == b.observation);
  CHECK(a.reward == b.reward);
  CHECK_THROWS_WITH(clipped.step(Action::Constant(std::nan(""))),
                    Catch::Contains("action[0]") && Catch::Contains("finite"));
}

TEST_CASE("pendulum resets in range, reproducibly, and truncates after 200 steps",
          "[env][pendulum]") {
  Pendulum a, b;
  const auto first = a.reset(42);
  CHECK(first == b.reset(42));
  CHECK(first != b.reset(43));
  for (std::uint64_t seed = 0; seed < 200; ++seed) {
    a.reset(seed);
    REQUIRE(std::abs(a.theta()) <= std::numbers::pi);
    REQUIRE(std::abs(a.theta_dot()) <= 1.0);
  }
  a.reset(42);
  b.reset(42);
  for (int t = 1; t <= 200; ++t) {
    const Action action = Action::Constant(std::sin(0.1 * t));
    const auto sa = a.step(action);
    const auto sb = b.step(action);
    REQUIRE(sa.observation == sb.observation);
    REQUIRE(sa.reward == sb.reward);
    REQUIRE_FALSE(sa.terminated);
    REQUIRE(sa.truncated == (t == 200));
  }
  CHECK(a.max_episode_steps() == 200);
  CHECK(Pendulum(Pendulum::Config{.max_episode_steps = 5}).max_episode_steps() == 5);
  CHECK_THROWS_WITH(Pendulum(Pendulum::Config{.max_episode_steps = 0}),
                    Catch::Contains("max_episode_steps = 0"));
}

TEST_CASE("angle_normalize follows Python's floor modulo", "[env][pendulum]") {
  CHECK(Pendulum::angle_normalize(0.3) == Approx(0.3));
  CHECK(Pendulum::angle_normalize(std::numbers::pi) == Approx(-std::numbers::pi));
  CHECK(Pendulum::angle_normalize(-std::numbers::pi) == Approx(-std::numbers::pi));
  CHECK(Pendulum::angle_normalize(7.0) == Approx(7.0 - 2 * std::numbers::pi));
  CHECK(Pendulum::angle_normalize(-4.0) == Approx(-4.0 + 2 * std::numbers::pi));
}
