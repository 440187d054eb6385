#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <nasrl/core/rng.hpp>
#include <nasrl/env/pendulum.hpp>
#include <nasrl/env/vec_env.hpp>
#include <vector>

#include "../support/refusing_env.hpp"

using namespace nasrl;
using env::Pendulum;
using env::VecEnv;

namespace {

struct Rollout {
  std::vector<Matrix<double, 3, Dynamic>> observations, final_observations;
  std::vector<Eigen::VectorXd> rewards;
  std::vector<std::vector<char>> terminated, truncated;
  std::vector<env::EpisodeRecord<Pendulum::Info>> episodes;
};

// Every step on the pool (Pendulum steps are small enough that the grain would keep them on
// the calling thread), so that the threads' sharing of the envs is what is tested. With
// `borrowed`, the steps run on that pool instead of the VecEnv's own.
Rollout rollout(Index n, int threads, int steps, core::ThreadPool* borrowed = nullptr) {
  VecEnv<Pendulum> envs(n, 2024, threads);
  envs.set_serial_below(0);
  core::Rng policy(7);
  Rollout r;
  r.observations.push_back(envs.reset());
  Matrix<float, 1, Dynamic> actions(1, n);
  for (int t = 0; t < steps; ++t) {
    for (Index i = 0; i < n; ++i) actions(0, i) = static_cast<float>(policy.uniform(-1.5, 1.5));
    if (borrowed != nullptr)
      envs.step(actions, *borrowed);
    else
      envs.step(actions);
    r.observations.push_back(envs.observations());
    r.final_observations.push_back(envs.final_observations());
    r.rewards.push_back(envs.rewards());
    r.terminated.push_back(envs.terminated());
    r.truncated.push_back(envs.truncated());
  }
  r.episodes = envs.take_finished_episodes();
  return r;
}

}  // namespace

TEST_CASE("VecEnv gives identical rollouts for 1, 2 and 3 threads", "[env][vec_env]") {
  const Index n = 7;      // uneven blocks
  const int steps = 450;  // crosses two auto-resets
  const Rollout one = rollout(n, 1, steps);
  for (int threads : {2, 3}) {
    const Rollout many = rollout(n, threads, steps);
    REQUIRE(many.observations == one.observations);
    REQUIRE(many.rewards == one.rewards);
    REQUIRE(many.terminated == one.terminated);
    REQUIRE(many.truncated == one.truncated);
    for (int t = 0; t < steps; ++t)
      for (Index i = 0; i < n; ++i)
        if (one.truncated[static_cast<std::size_t>(t)][static_cast<std::size_t>(i)])
          REQUIRE(many.final_observations[static_cast<std::size_t>(t)].col(i) ==
                  one.final_observations[static_cast<std::size_t>(t)].col(i));
    REQUIRE(many.episodes.size() == one.episodes.size());
    for (std::size_t k = 0; k < one.episodes.size(); ++k) {
      REQUIRE(many.episodes[k].env_index == one.episodes[k].env_index);
      REQUIRE(many.episodes[k].episode_return == one.episodes[k].episode_return);
    }
  }
}

TEST_CASE("VecEnv stepped on a borrowed pool gives the rollout of its own threads",
          "[env][vec_env]") {
  const Index n = 7;
  const int steps = 450;
  const Rollout own = rollout(n, 2, steps);
  for (int threads : {1, 2, 3}) {
    core::ThreadPool trainer_pool(threads, core::Denormals::flush);
    const Rollout borrowed = rollout(n, 1, steps, &trainer_pool);
    REQUIRE(borrowed.observations == own.observations);
    REQUIRE(borrowed.rewards == own.rewards);
    REQUIRE(borrowed.truncated == own.truncated);
    REQUIRE(borrowed.episodes.size() == own.episodes.size());
  }
}

namespace {
// Its reward is a subnormal product: zero wherever the physics would run flushed.
class UnderflowEnv {
 public:
  static constexpr int obs_dim = 1;
  static constexpr int act_dim = 1;
  using Observation = Vector<double, 1>;
  using Action = Vector<double, 1>;
  struct Info {};
  struct Config {};
  explicit UnderflowEnv(const Config&) {}
  Observation reset(std::uint64_t) { return Observation::Zero(); }
  env::Step<1, Info> step(const Action&) {
    volatile double a = 1e-300;
    volatile double b = 1e-20;
    env::Step<1, Info> result;
    result.observation = Observation::Zero();
    result.reward = a * b;
    return result;
  }
  [[nodiscard]] int max_episode_steps() const { return 10; }
};
}  // namespace

TEST_CASE("VecEnv steps with gradual underflow on a flushing pool's threads too",
          "[env][vec_env]") {
  VecEnv<UnderflowEnv> envs(6, 1, 1);
  envs.set_serial_below(0);
  envs.reset();
  const Matrix<double, 1, Dynamic> actions = Matrix<double, 1, Dynamic>::Zero(1, 6);
  envs.step(actions);
  REQUIRE((envs.rewards().array() > 0.0).all());
  for (int threads : {1, 2}) {
    core::ThreadPool flushing(threads, core::Denormals::flush);
    envs.step(actions, flushing);
    REQUIRE((envs.rewards().array() > 0.0).all());
  }
}

TEST_CASE("VecEnv seeds env i from (seed, i), auto-resets and records episodes", "[env][vec_env]") {
  const Index n = 3;
  const std::uint64_t seed = 99;
  VecEnv<Pendulum> envs(n, seed, 2);
  const auto& first = envs.reset();
  std::vector<Pendulum> reference(static_cast<std::size_t>(n));
  std::vector<core::Rng> streams;
  for (Index i = 0; i < n; ++i) {
    streams.push_back(core::Rng(seed).split(static_cast<std::uint64_t>(i)));
    REQUIRE(first.col(i) ==
            reference[static_cast<std::size_t>(i)].reset(streams.back().next_u64()));
  }
  std::vector<double> returns(static_cast<std::size_t>(n), 0.0);
  const Matrix<double, 1, Dynamic> actions = Matrix<double, 1, Dynamic>::Constant(1, n, 0.3);
  for (int t = 1; t <= 200; ++t) {
    envs.step(actions);
    for (Index i = 0; i < n; ++i) {
      const auto u = static_cast<std::size_t>(i);
      const auto expected = reference[u].step(Pendulum::Action::Constant(0.3));
      returns[u] += expected.reward;
      REQUIRE(envs.rewards()[i] == expected.reward);
      REQUIRE(envs.truncated()[u] == (t == 200 ? 1 : 0));
      REQUIRE_FALSE(envs.terminated()[u]);
      if (t < 200) {
        REQUIRE(envs.observations().col(i) == expected.observation);
      } else {
        REQUIRE(envs.final_observations().col(i) == expected.observation);
        REQUIRE(envs.observations().col(i) == reference[u].reset(streams[u].next_u64()));
      }
    }
  }
  const auto episodes = envs.take_finished_episodes();
  REQUIRE(episodes.size() == static_cast<std::size_t>(n));
  for (Index i = 0; i < n; ++i) {
    CHECK(episodes[static_cast<std::size_t>(i)].env_index == i);
    CHECK(episodes[static_cast<std::size_t>(i)].length == 200);
    CHECK(episodes[static_cast<std::size_t>(i)].episode_return ==
          Approx(returns[static_cast<std::size_t>(i)]).epsilon(1e-12));
  }
  CHECK(envs.take_finished_episodes().empty());
  envs.step(actions);
  CHECK_FALSE(envs.truncated()[0]);
  reference[0].step(Pendulum::Action::Constant(0.3));
  CHECK(envs.env(0).theta() == reference[0].theta());
}

TEST_CASE("VecEnv steps only the environments flagged active", "[env][vec_env]") {
  const Index n = 5;
  for (int threads : {1, 2}) {
    VecEnv<Pendulum> masked(n, 3, threads), full(n, 3, threads);
    masked.set_serial_below(0);
    masked.reset();
    full.reset();
    // Env 1 stops after 50 steps and env 3 never moves; the others step as in a full VecEnv, and
    // env 4 crosses its auto-reset at step 200.
    std::vector<char> active{1, 1, 1, 0, 1};
    const Matrix<double, 3, 1> still = masked.observations().col(3);
    const Matrix<double, 1, Dynamic> actions = Matrix<double, 1, Dynamic>::Constant(1, n, -0.4);
    for (int t = 1; t <= 210; ++t) {
      if (t == 51) active[1] = 0;
      const Matrix<double, 3, 1> paused = masked.observations().col(1);
      masked.step(actions, active);
      full.step(actions);
      for (Index i : {0, 2, 4}) {
        const auto u = static_cast<std::size_t>(i);
        REQUIRE(masked.observations().col(i) == full.observations().col(i));
        REQUIRE(masked.rewards()[i] == full.rewards()[i]);
        REQUIRE(masked.truncated()[u] == full.truncated()[u]);
      }
      REQUIRE(masked.observations().col(3) == still);
      REQUIRE(masked.rewards()[3] == 0.0);
      if (t > 50) {
        REQUIRE(masked.observations().col(1) == paused);
        REQUIRE_FALSE(masked.truncated()[1]);
      }
    }
    // The three active envs each finished one 200-step episode; the paused ones none.
    const auto episodes = masked.take_finished_episodes();
    REQUIRE(episodes.size() == 3);
    for (const auto& episode : episodes) CHECK(episode.env_index % 2 == 0);
    // An inactive environment's action is not read, so it need not be finite.
    Matrix<double, 1, Dynamic> unread = actions;
    unread(0, 3) = std::numeric_limits<double>::quiet_NaN();
    CHECK_NOTHROW(masked.step(unread, active));
    unread(0, 0) = std::numeric_limits<double>::quiet_NaN();
    CHECK_THROWS_WITH(masked.step(unread, active), Catch::Contains("env 0 action[0]"));
    CHECK_THROWS_WITH(masked.step(actions, std::vector<char>(4, 1)),
                      Catch::Contains("4 activity flags") && Catch::Contains("(5)"));
  }
}

TEST_CASE("VecEnv rejects bad actions and bad sizes", "[env][vec_env]") {
  VecEnv<Pendulum> envs(4, 1, 2);
  envs.reset();
  Matrix<double, 1, Dynamic> actions = Matrix<double, 1, Dynamic>::Zero(1, 4);
  actions(0, 2) = std::nan("");
  CHECK_THROWS_WITH(envs.step(actions), Catch::Contains("env 2") && Catch::Contains("action[0]"));
  CHECK_THROWS_WITH(envs.step(Matrix<double, 1, Dynamic>::Zero(1, 3)),
                    Catch::Contains("1 x 3") && Catch::Contains("expected 1 x 4"));
  CHECK_THROWS_WITH(envs.env(4), Catch::Contains("index 4"));
  CHECK_THROWS_WITH(VecEnv<Pendulum>(0, 1, 1), Catch::Contains("n = 0"));
  // Refused before any buffer of n columns is allocated (a negative n was a std::bad_alloc).
  CHECK_THROWS_WITH(VecEnv<Pendulum>(-3, 1, 1), Catch::Contains("n = -3 environments, expected 1"));
  CHECK_THROWS_WITH(VecEnv<Pendulum>(2, 1, 0), Catch::Contains("threads = 0"));
}

TEST_CASE("VecEnv propagates an exception thrown on a worker thread", "[env][vec_env]") {
  for (int threads : {1, 2, 3}) {
    VecEnv<RefusingEnv> envs(40, 1, threads);
    envs.reset();
    Matrix<double, 1, Dynamic> actions = Matrix<double, 1, Dynamic>::Zero(1, 40);
    actions(0, 37) = 0.9;
    actions(0, 21) = 0.75;  // the lowest failing env is reported, whichever thread ran it
    CHECK_THROWS_WITH(envs.step(actions), Catch::Contains("refused action 0.75"));
    actions.setZero();
    envs.reset();
    CHECK_NOTHROW(envs.step(actions));
  }
}
