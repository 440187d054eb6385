// The training program that test_hard_stop kills: PPO on Pendulum with a checkpoint after every
// iteration, --resume to continue from it, and SIGINT/SIGTERM answered with a final checkpoint.
//   pendulum_run CHECKPOINT ITERATIONS [--resume]
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <nasrl/core/stop_signals.hpp>
#include <nasrl/env/pendulum.hpp>
#include <nasrl/rl/ppo.hpp>
#include <string>

#include "../../support/test_config.hpp"

using namespace nasrl;

int main(int argc, char** argv) {
  if (argc < 3 || argc > 4 || (argc == 4 && std::string(argv[3]) != "--resume")) {
    std::cerr << "usage: pendulum_run CHECKPOINT ITERATIONS [--resume]\n";
    return 2;
  }
  const std::filesystem::path checkpoint = argv[1];
  const long iterations = std::atol(argv[2]);
  try {
    rl::PpoConfig config = test_config(4, 32, 2);
    config.policy_hidden = {256, 256};  // a ~0.9 MB checkpoint: kills land inside its writes
    config.checkpoint = checkpoint.string();
    config.checkpoint_every = 1;
    env::VecEnv<env::Pendulum> envs(config.num_envs, 3, 1);
    rl::Ppo<env::Pendulum> ppo(config, envs, core::Rng{1});
    if (argc == 4 && std::filesystem::exists(checkpoint)) ppo.load_checkpoint(checkpoint);
    const core::StopSignals signals;
    ppo.train(iterations * config.samples_per_iteration(), [&](const rl::IterationStats&) {
      if (core::StopSignals::stop_requested()) ppo.request_stop();
    });
    if (core::StopSignals::stop_requested()) {
      ppo.save_checkpoint(checkpoint);
      std::cout << "pendulum_run: stopped by signal " << core::StopSignals::received_signal()
                << " after iteration " << ppo.iteration() << ", checkpoint at "
                << checkpoint.string() << std::endl;
      return 0;
    }
    std::cout << "pendulum_run: done, iteration " << ppo.iteration() << std::endl;
    return 0;
  } catch (const Error& error) {
    std::cerr << "pendulum_run: " << error.what() << "\n";
    return 1;
  }
}
