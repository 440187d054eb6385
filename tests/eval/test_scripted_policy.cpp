#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <nasrl/env/pendulum.hpp>
#include <nasrl/env/vec_env.hpp>
#include <nasrl/eval/evaluate.hpp>
#include <nasrl/eval/scripted_policy.hpp>

using namespace nasrl;
using Pendulum = env::Pendulum;

namespace {

// Brakes on the raw angular velocity, clipped to the action range; a normaliser that moved the
// observation would change its torques.
Pendulum::Action brake(const Pendulum::Observation& obs) {
  return Pendulum::Action::Constant(std::clamp(-0.3 * obs[2], -1.0, 1.0));
}

// The same episode without evaluate_all: reset with the episode's seed, act on raw observations.
double direct_return(std::uint64_t seed, int episode) {
  Pendulum pendulum;
  Pendulum::Observation obs = pendulum.reset(eval::episode_seed(seed, episode));
  double total = 0.0;
  for (;;) {
    const auto step = pendulum.step(brake(obs));
    total += step.reward;
    obs = step.observation;
    if (step.terminated || step.truncated) return total;
  }
}

}  // namespace

TEST_CASE("a scripted policy is judged on raw observations, episode by episode as flown alone",
          "[eval]") {
  env::VecEnv<Pendulum> envs(4, 1, 2);
  eval::EvalOptions options;
  options.episodes = 4;
  options.seed = 9;
  const eval::ScriptedPolicy<Pendulum, decltype(&brake)> scripted(&brake, "brake");
  const auto row =
      eval::evaluate_policy(scripted, envs, eval::raw_observations<Pendulum>(), options);
  double expected = 0.0;
  for (int e = 0; e < options.episodes; ++e) expected += direct_return(options.seed, e);
  CHECK(row.mean_return == Approx(expected / options.episodes).epsilon(1e-12));
  CHECK(row.arch == "brake");
  CHECK(row.params == 0);
}

TEST_CASE("raw_observations leaves every observation as it is", "[eval]") {
  const auto norm = eval::raw_observations<Pendulum>();
  Pendulum::Observation obs(0.25, -0.5, 7.75);
  Pendulum::Observation out;
  norm.normalize(obs, out);
  CHECK(out == obs);
}

TEST_CASE("a scripted policy refuses a batch of another observation size by name", "[eval]") {
  eval::ScriptedPolicy<Pendulum, decltype(&brake)> scripted(&brake, "brake");
  const Matrix<double> wrong = Matrix<double>::Zero(2, 3);
  CHECK_THROWS_WITH(scripted.forward(wrong),
                    Catch::Contains("'brake'") && Catch::Contains("expected 3"));
}
