// Included by the build's patched copy of RLtools' PPO Pendulum program (training.cpp, see
// rltools_patch.cmake): the seeds to run from its command line, and per seed one line that
// rltools_side_by_side.sh reads. Compiled as that program is, as C++17.
#pragma once

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>

namespace nasrl_peer {

// `peer_rltools_ppo_pendulum [FIRST [LAST]]`: seeds FIRST..LAST, FIRST alone is one seed, and no
// argument keeps upstream's seed 0.
struct Seeds {
  unsigned long first = 0;
  unsigned long end = 1;

  Seeds(int argc, char** argv) {
    if (argc > 3) usage(argv[0]);
    if (argc > 1) first = parse(argv[1], argv[0]);
    const unsigned long last = argc > 2 ? parse(argv[2], argv[0]) : first;
    if (last < first) usage(argv[0]);
    end = last + 1;
  }

 private:
  [[noreturn]] static void usage(const char* program) {
    std::fprintf(stderr, "usage: %s [FIRST_SEED [LAST_SEED]]\n", program);
    std::exit(2);
  }

  static unsigned long parse(const char* text, const char* program) {
    char* rest = nullptr;
    errno = 0;
    const unsigned long value = std::strtoul(text, &rest, 10);
    if (*text < '0' || *text > '9' || *rest != '\0' || errno == ERANGE) usage(program);
    return value;
  }
};

// RLtools' timing step sets `start` after the training state's init, so this times the training
// loop alone, as BM_PpoPendulumRltoolsConfig times `train` alone.
inline double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// key=value, one line per seed; the return is RLtools' own final evaluation (1000 episodes).
inline void report(unsigned long seed, double train_s, unsigned long env_steps,
                   double final_return) {
  std::printf(
      "RESULT program=rltools seed=%lu train_s=%.6f env_steps=%lu env_steps_per_s=%.0f "
      "final_return=%.4f\n",
      seed, train_s, env_steps, static_cast<double>(env_steps) / train_s, final_return);
  std::fflush(stdout);
}

}  // namespace nasrl_peer
