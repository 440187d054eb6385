#pragma once
// What one PPO iteration reports, and the side effects of a run that need no trainer state: the
// progress line and the CSV log (one row per iteration).

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "nasrl/core/error.hpp"

namespace nasrl::rl {

struct IterationStats {
  long iteration = 0;
  long env_steps = 0;
  double steps_per_second = 0;
  double mean_episode_return = NAN;  // over the last 100 finished episodes
  double mean_episode_length = NAN;
  long episodes = 0;  // finished in this iteration
  double policy_loss = 0;
  double value_loss = 0;
  double entropy = 0;
  double approx_kl = 0;
  double clip_fraction = 0;
  double grad_norm = 0;
  double learning_rate = 0;
  double eta_seconds = 0;
  double communication_seconds = 0;  // in collectives (distributed training), this iteration
};

// The returns and lengths of the last `capacity` finished episodes (the progress line's mean), in
// a ring allocated once: a training loop that adds to it allocates nothing.
class EpisodeWindow {
 public:
  explicit EpisodeWindow(std::size_t capacity = 100) : returns_(capacity), lengths_(capacity) {}

  [[nodiscard]] std::size_t capacity() const { return returns_.size(); }
  [[nodiscard]] std::size_t size() const { return size_; }
  void clear() { first_ = size_ = 0; }

  // Adds an episode; beyond capacity the oldest is dropped.
  void add(double episode_return, double length) {
    const std::size_t slot = (first_ + size_) % capacity();
    returns_[slot] = episode_return;
    lengths_[slot] = length;
    if (size_ < capacity())
      ++size_;
    else
      first_ = (first_ + 1) % capacity();
  }

  // Episode k, oldest first.
  [[nodiscard]] double episode_return(std::size_t k) const {
    return returns_[(first_ + k) % capacity()];
  }
  [[nodiscard]] double length(std::size_t k) const { return lengths_[(first_ + k) % capacity()]; }

  // Sums oldest first, the order of the former deque's accumulate.
  [[nodiscard]] double return_sum() const {
    double sum = 0.0;
    for (std::size_t k = 0; k < size_; ++k) sum += episode_return(k);
    return sum;
  }
  [[nodiscard]] double length_sum() const {
    double sum = 0.0;
    for (std::size_t k = 0; k < size_; ++k) sum += length(k);
    return sum;
  }

 private:
  std::vector<double> returns_, lengths_;
  std::size_t first_ = 0;
  std::size_t size_ = 0;
};

// "1h02m" from 1 h and up, "3m07s" below.
inline std::string format_duration(double seconds) {
  const long s = std::lround(std::max(seconds, 0.0));
  char text[32];
  if (s >= 3600)
    std::snprintf(text, sizeof text, "%ldh%02ldm", s / 3600, (s / 60) % 60);
  else
    std::snprintf(text, sizeof text, "%ldm%02lds", s / 60, s % 60);
  return text;
}

// One line on stderr. Until the first episode ends there is no return to show: a dash, not nan.
inline void print_progress(const IterationStats& s, long total_iterations) {
  char episode_return[24] = "         -";
  if (std::isfinite(s.mean_episode_return))
    std::snprintf(episode_return, sizeof episode_return, "%10.2f", s.mean_episode_return);
  std::fprintf(stderr, "iter %5ld/%ld | steps %10ld | %9.0f steps/s | return %s | ETA %s\n",
               s.iteration, total_iterations, s.env_steps, s.steps_per_second, episode_return,
               format_duration(s.eta_seconds).c_str());
}

// Appends one row per iteration. The first row of a run starts a new file with the header,
// unless the file exists and the run continues past iteration 1 (a resumed run appends).
class CsvLog {
 public:
  void append(const std::string& path, const IterationStats& s) {
    const bool fresh = !header_written_ && !(std::filesystem::exists(path) && s.iteration > 1);
    std::ofstream out(path, fresh ? std::ios::trunc : std::ios::app);
    core::require(static_cast<bool>(out), "Trainer: cannot write CSV log '", path, "'");
    if (fresh)
      out << "iteration,env_steps,steps_per_second,mean_episode_return,mean_episode_length,"
             "episodes,policy_loss,value_loss,entropy,approx_kl,clip_fraction,grad_norm,"
             "learning_rate,communication_seconds\n";
    header_written_ = true;
    out << s.iteration << ',' << s.env_steps << ',' << s.steps_per_second << ','
        << s.mean_episode_return << ',' << s.mean_episode_length << ',' << s.episodes << ','
        << s.policy_loss << ',' << s.value_loss << ',' << s.entropy << ',' << s.approx_kl << ','
        << s.clip_fraction << ',' << s.grad_norm << ',' << s.learning_rate << ','
        << s.communication_seconds << '\n';
  }

 private:
  bool header_written_ = false;
};

}  // namespace nasrl::rl
