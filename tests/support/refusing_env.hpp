#pragma once
// A one-dimensional environment whose step throws for actions above 0.7: failures on worker
// threads must reach VecEnv's caller.
#include <cstdint>
#include <nasrl/core/error.hpp>
#include <nasrl/env/env.hpp>

class RefusingEnv {
 public:
  static constexpr int obs_dim = 1;
  static constexpr int act_dim = 1;
  using Observation = nasrl::Vector<double, 1>;
  using Action = nasrl::Vector<double, 1>;
  struct Info {};
  struct Config {};
  explicit RefusingEnv(const Config&) {}
  Observation reset(std::uint64_t) { return Observation::Zero(); }
  nasrl::env::Step<1, Info> step(const Action& action) {
    nasrl::core::require(action[0] <= 0.7, "RefusingEnv: refused action ", action[0]);
    return {};
  }
  [[nodiscard]] int max_episode_steps() const { return 10; }
};
