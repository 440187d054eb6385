#pragma once
// The PpoConfig the tests start from: num_envs envs x rollout_steps steps cut into `minibatches`
// minibatches, on one env thread (results do not depend on it) and without the progress line;
// every other field keeps its reference default.

#include <nasrl/rl/config.hpp>

inline nasrl::rl::PpoConfig test_config(int num_envs, int rollout_steps, int minibatches = 4) {
  nasrl::rl::PpoConfig config;
  config.num_envs = num_envs;
  config.rollout_steps = rollout_steps;
  config.env_threads = 1;
  config.minibatches = minibatches;
  config.progress = false;
  return config;
}
