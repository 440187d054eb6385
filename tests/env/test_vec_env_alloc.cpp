// Proves that VecEnv::step allocates nothing once constructed and reset. Counts every global
// operator new in this test executable (Eigen's fixed-size temporaries use none; the buffers
// are sized in the constructor).
#include <atomic>

#include "../support/counting_new.hpp"

#include <catch2/catch.hpp>
#include <nasrl/env/pendulum.hpp>
#include <nasrl/env/vec_env.hpp>

using namespace nasrl;

TEST_CASE("VecEnv::step allocates nothing, across auto-resets", "[env][vec_env][alloc]") {
  for (int threads : {1, 2}) {
    env::VecEnv<env::Pendulum> envs(16, 5, threads);
    envs.reset();
    const Matrix<double, 1, Dynamic> actions = Matrix<double, 1, Dynamic>::Constant(1, 16, -0.4);
    envs.step(actions);
    const long before = operator_new_calls.load();
    for (int t = 0; t < 300; ++t) envs.step(actions);  // episodes end at step 200
    const long allocations = operator_new_calls.load() - before;
    CHECK(allocations == 0);
    CHECK(envs.take_finished_episodes().size() == 16);
  }
}

TEST_CASE("reading and clearing the finished episodes every step allocates nothing",
          "[env][vec_env][alloc]") {
  env::VecEnv<env::Pendulum> envs(16, 5, 1);
  envs.reset();
  const Matrix<double, 1, Dynamic> actions = Matrix<double, 1, Dynamic>::Constant(1, 16, -0.4);
  envs.step(actions);
  const long before = operator_new_calls.load();
  std::size_t episodes = 0;
  for (int t = 0; t < 300; ++t) {
    envs.step(actions);
    episodes += envs.finished_episodes().size();
    envs.clear_finished_episodes();
  }
  CHECK(operator_new_calls.load() - before == 0);
  CHECK(episodes == 16);
  CHECK(envs.finished_episodes().empty());
}
