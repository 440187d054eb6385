#pragma once
// VecEnv<E>: N copies of an environment stepped in lockstep by a fixed pool of threads, with
// batched obs_dim x N observations, auto-reset and per-episode bookkeeping.
//
// Determinism: env i draws the seed of each new episode from its own stream
// core::Rng(seed).split(i), and every env is stepped by exactly one thread per step, so results
// are bitwise identical for any thread count. The envs are stepped by a core::ThreadPool of T
// threads (created once in the constructor), or by a pool the caller lends to step() (a trainer's,
// whose threads then serve both): each thread claims chunks of its own segment of n/T envs first
// (so an env stays on one core's cache) and then of the others', so a thread that the OS delays
// (a shared machine) leaves its share to the others instead of stalling the step.
//
// Grain: a step whose work is too small to share (64 Pendulums: handing chunks to another core
// costs about as much as stepping them, benchmarks/README "env") runs on the calling thread alone.
// The time per environment is measured (on the calling thread's own share when the pool works, on
// one step in 16 when it does not), and a step goes to the pool only while that estimate times n
// exceeds serial_below (default 20 us, see set_serial_below). Which thread steps an env never
// changes its result, so this choice, which depends on timing, cannot change any rollout.
//
// Flags are std::vector<char> (1 = true) rather than std::vector<bool> so that threads may write
// neighbouring entries concurrently.

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <thread>
#include <type_traits>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "nasrl/core/checkpoint.hpp"
#include "nasrl/core/denormals.hpp"
#include "nasrl/core/error.hpp"
#include "nasrl/core/rng.hpp"
#include "nasrl/core/thread_pool.hpp"
#include "nasrl/core/types.hpp"
#include "nasrl/env/env.hpp"

namespace nasrl::env {

template <class Info>
struct EpisodeRecord {
  Index env_index = 0;
  double episode_return = 0.0;  // undiscounted sum of rewards
  int length = 0;               // steps
  Info final_info{};            // info of the episode's last step
};

template <Env E>
requires std::constructible_from<E, const typename E::Config&>
class VecEnv {
 public:
  static constexpr int obs_dim = E::obs_dim;
  static constexpr int act_dim = E::act_dim;
  using Info = typename E::Info;
  using Config = typename E::Config;
  // obs_dim x n and act_dim x n, stored with dynamic sizes so that every env type shares the
  // trainer's and evaluator's Eigen kernels.
  using Observations = Matrix<double>;
  using Actions = Matrix<double>;

  VecEnv(Index n, std::uint64_t seed, int threads, Config config = {})
      : observations_(obs_dim, checked_size(n)),  // before any member allocates n columns
        final_observations_(obs_dim, n),
        actions_(act_dim, n),
        rewards_(Eigen::VectorXd::Zero(n)),
        terminated_(static_cast<std::size_t>(n), 0),
        truncated_(static_cast<std::size_t>(n), 0),
        infos_(static_cast<std::size_t>(n)),
        episode_return_(static_cast<std::size_t>(n), 0.0),
        episode_length_(static_cast<std::size_t>(n), 0) {
    core::require(threads >= 1, "VecEnv: threads = ", threads, ", expected threads >= 1");
    const core::Rng root(seed);
    envs_.reserve(static_cast<std::size_t>(n));
    episode_seeds_.reserve(static_cast<std::size_t>(n));
    for (Index i = 0; i < n; ++i) {
      envs_.push_back(std::make_unique<E>(config));
      episode_seeds_.push_back(root.split(static_cast<std::uint64_t>(i)));
    }
    finished_.reserve(static_cast<std::size_t>(n));
    observations_.setZero();
    final_observations_.setZero();
    actions_.setZero();
    threads_ = static_cast<int>(std::min<Index>(threads, n));
    pool_ = std::make_unique<core::ThreadPool>(threads_);
  }

  VecEnv(const VecEnv&) = delete;
  VecEnv& operator=(const VecEnv&) = delete;

  [[nodiscard]] Index size() const { return static_cast<Index>(envs_.size()); }
  [[nodiscard]] int threads() const { return threads_; }

  // Steps whose measured work (time per env x n) is below `seconds` run on the calling thread;
  // 0 sends every step to the pool. Resets always use the pool.
  void set_serial_below(double seconds) {
    core::require(std::isfinite(seconds) && seconds >= 0.0, "VecEnv::set_serial_below: ", seconds,
                  " s, expected a finite value >= 0");
    serial_below_ = seconds;
  }
  [[nodiscard]] double serial_below() const { return serial_below_; }
  // Whether the last step() used the worker threads (false with one thread).
  [[nodiscard]] bool last_step_parallel() const { return last_step_parallel_; }
  // The current estimate of one env's step time (s), 0 before the first step.
  [[nodiscard]] double seconds_per_env_step() const { return seconds_per_env_; }

  // Starts a new episode in every environment; returns the first observations (obs_dim x n).
  const Observations& reset() {
    run(Job::reset, *pool_);
    std::fill(episode_return_.begin(), episode_return_.end(), 0.0);
    std::fill(episode_length_.begin(), episode_length_.end(), 0);
    std::fill(terminated_.begin(), terminated_.end(), 0);
    std::fill(truncated_.begin(), truncated_.end(), 0);
    finished_.clear();
    return observations_;
  }

  // Steps every environment with column i of `actions` (act_dim x n, any scalar type).
  // Environments whose episode ends are reset at once: observations() then holds the first
  // observation of the new episode and final_observations() the last one of the finished one.
  // NaN/Inf actions are rejected before any environment moves. An exception thrown by an
  // environment (on any thread) is rethrown here, the one of the lowest env index; some of the
  // others have stepped and some not, so call reset() before stepping again.
  template <class Derived>
  void step(const Eigen::MatrixBase<Derived>& actions) {
    step_where(actions, nullptr, *pool_);
  }

  // step() on `pool`'s threads instead of this VecEnv's own: a trainer steps its environments on
  // the pool that runs its learning, so that two pools' threads do not compete for the cores.
  // The physics runs with gradual underflow whichever pool's threads run it (KeepDenormals), so
  // the results are those of step().
  template <class Derived>
  void step(const Eigen::MatrixBase<Derived>& actions, core::ThreadPool& pool) {
    step_where(actions, nullptr, pool);
  }

  // step() of the environments i with active[i] != 0 alone (n entries): the others neither move
  // nor reset, and report reward 0, no ending, and their observation from before; their actions
  // are not read. For evaluations that fill part of the VecEnv, or whose episodes end at
  // different times.
  template <class Derived>
  void step(const Eigen::MatrixBase<Derived>& actions, std::span<const char> active) {
    core::require(static_cast<Index>(active.size()) == size(), "VecEnv::step: ", active.size(),
                  " activity flags, expected one per environment (", size(), ")");
    step_where(actions, active.data(), *pool_);
  }

  [[nodiscard]] const Observations& observations() const { return observations_; }
  // Column i is meaningful only where env i ended in the last step (terminated or truncated).
  [[nodiscard]] const Observations& final_observations() const { return final_observations_; }
  [[nodiscard]] const Eigen::VectorXd& rewards() const { return rewards_; }
  [[nodiscard]] const std::vector<char>& terminated() const { return terminated_; }
  [[nodiscard]] const std::vector<char>& truncated() const { return truncated_; }
  [[nodiscard]] const std::vector<Info>& infos() const { return infos_; }

  // Episodes that ended since the last take_finished_episodes() or clear_finished_episodes(), in
  // order of (step, env index). Reading them and then clearing keeps the storage: a training loop
  // that does so every step allocates nothing.
  [[nodiscard]] const std::vector<EpisodeRecord<Info>>& finished_episodes() const {
    return finished_;
  }
  void clear_finished_episodes() { finished_.clear(); }

  // The same records, moved out (the next step allocates new storage for its own).
  std::vector<EpisodeRecord<Info>> take_finished_episodes() {
    std::vector<EpisodeRecord<Info>> taken = std::move(finished_);
    finished_ = {};
    finished_.reserve(static_cast<std::size_t>(size()));
    return taken;
  }

  // Saves what continues the environments exactly: every env's state (E must be a SnapshotEnv),
  // episode seed streams, running episode returns and lengths, and the current observations.
  void save(core::CheckpointWriter& writer,
            const std::string& prefix) const requires SnapshotEnv<E> {
    writer.add_int(prefix + "/size", size());
    writer.add_matrix(prefix + "/observations", observations_);
    for (Index i = 0; i < size(); ++i) {
      const auto u = static_cast<std::size_t>(i);
      const std::string base = prefix + "/" + std::to_string(i);
      envs_[u]->save_state(writer, base + "/env");
      writer.add_rng(base + "/episode_seeds", episode_seeds_[u]);
      writer.add_matrix(base + "/episode_return",
                        Matrix<double, 1, 1>::Constant(episode_return_[u]));
      writer.add_int(base + "/episode_length", episode_length_[u]);
    }
  }

  // All or nothing: when an environment's state is refused (another config, a replay that goes
  // elsewhere), every environment gets back the state it had before.
  void load(const core::CheckpointReader& reader,
            const std::string& prefix) requires SnapshotEnv<E> {
    const std::int64_t count = reader.read_int(prefix + "/size");
    core::require(count == size(), "checkpoint '", reader.source(), "': ", prefix, " has ", count,
                  " environments, this VecEnv ", size());
    reader.check_matrix(prefix + "/observations", observations_);
    core::load_or_restore(
        [&](core::CheckpointWriter& writer) { save(writer, prefix); },
        [&] { read_states(reader, prefix); },
        [&](const core::CheckpointReader& before) { read_states(before, prefix); });
    finished_.clear();
  }

  E& env(Index i) {
    core::require(i >= 0 && i < size(), "VecEnv::env: index ", i, ", expected 0 <= i < ", size());
    return *envs_[static_cast<std::size_t>(i)];
  }

 private:
  void read_states(const core::CheckpointReader& reader,
                   const std::string& prefix) requires SnapshotEnv<E> {
    reader.read_matrix(prefix + "/observations", observations_);
    for (Index i = 0; i < size(); ++i) {
      const auto u = static_cast<std::size_t>(i);
      const std::string base = prefix + "/" + std::to_string(i);
      envs_[u]->load_state(reader, base + "/env");
      reader.read_rng(base + "/episode_seeds", episode_seeds_[u]);
      Matrix<double, 1, 1> episode_return;
      reader.read_matrix(base + "/episode_return", episode_return);
      const std::int64_t length = reader.read_int(base + "/episode_length");
      core::require(length >= 0 && length <= envs_[u]->max_episode_steps(), "checkpoint '",
                    reader.source(), "': ", base, "/episode_length = ", length, ", expected 0..",
                    envs_[u]->max_episode_steps());
      episode_return_[u] = episode_return(0, 0);
      episode_length_[u] = static_cast<int>(length);
    }
  }

  enum class Job { reset, step };

  // The caller's storage when it already holds doubles laid out as an act_dim x n column-major
  // matrix: the workers then read it in place. A copy would make the calling thread write, and the
  // other cores fetch, every action line twice per step (for 1024 Pendulums about as long as the
  // step's serial share).
  template <class Derived>
  static const double* contiguous_actions(const Eigen::MatrixBase<Derived>& actions) {
    if constexpr (std::is_same_v<typename Derived::Scalar, double> &&
                  (Derived::Flags & Eigen::DirectAccessBit) != 0) {
      const Derived& direct = actions.derived();
      if (direct.colStride() == act_dim && (act_dim == 1 || direct.rowStride() == 1))
        return direct.data();
    }
    return nullptr;
  }

  template <class Derived>
  void step_where(const Eigen::MatrixBase<Derived>& actions, const char* active,
                  core::ThreadPool& pool) {
    core::require(actions.rows() == act_dim && actions.cols() == size(),
                  "VecEnv::step: actions are ", actions.rows(), " x ", actions.cols(),
                  ", expected ", act_dim, " x ", size());
    action_data_ = contiguous_actions(actions);
    if (action_data_ == nullptr) {
      actions_ = actions.template cast<double>();
      action_data_ = actions_.data();
    }
    const Eigen::Map<const Actions> checked(action_data_, act_dim, size());
    // One vectorised test on the calling thread (a serial share of every step); the element-wise
    // search only to name the offending entry of an environment that steps.
    if (!checked.allFinite())
      for (Index i = 0; i < size(); ++i)
        for (Index k = 0; k < act_dim && (active == nullptr || active[i] != 0); ++k)
          core::require(std::isfinite(checked(k, i)), "VecEnv::step: env ", i, " action[", k,
                        "] = ", checked(k, i), ", expected a finite value");
    active_ = active;
    run(Job::step, pool);
    action_data_ = nullptr;
    if (ended_.load(std::memory_order_relaxed) == 0) return;
    for (Index i = 0; i < size(); ++i) {
      const auto u = static_cast<std::size_t>(i);
      if (!terminated_[u] && !truncated_[u]) continue;
      finished_.push_back({i, episode_return_[u], episode_length_[u], infos_[u]});
      episode_return_[u] = 0.0;
      episode_length_[u] = 0;
    }
  }

  void run(Job job, core::ThreadPool& pool) {
    job_ = job;
    ended_.store(0, std::memory_order_relaxed);
    const bool parallel = pool.size() > 1 && (job == Job::reset || wants_pool());
    if (job == Job::step) last_step_parallel_ = parallel;
    if (!parallel) {
      // Timed only where the estimate matters (a pool exists), and on one step in 16: two clock
      // reads are a noticeable share of a small serial step.
      const bool timed = pool.size() > 1 && job == Job::step && serial_steps_++ % 16 == 0;
      core::ThreadPool::CallerTiming timing;
      if (timed) timing.start = std::chrono::steady_clock::now();
      run_chunk(0, size());
      if (timed) {
        timing.end = std::chrono::steady_clock::now();
        measure(timing, size());
      }
      return;
    }
    const Index min_chunk =
        seconds_per_env_ > 0.0
            ? std::max<Index>(1, static_cast<Index>(std::ceil(min_chunk_time / seconds_per_env_)))
            : 1;
    core::ThreadPool::CallerTiming timing;
    const Index own = pool.parallel_chunks(
        size(), min_chunk, [this](Index begin, Index end, int) { run_chunk(begin, end); }, &timing);
    if (job == Job::step) measure(timing, own);
  }

  // Serial grain with hysteresis (the pool again only above 1.5 x serial_below), so that a cost
  // near the threshold does not flip the mode every step.
  [[nodiscard]] bool wants_pool() const {
    if (serial_below_ <= 0.0 || seconds_per_env_ <= 0.0) return serial_below_ <= 0.0;
    const double work = seconds_per_env_ * static_cast<double>(size());
    return last_step_parallel_ ? work >= serial_below_ : work >= 1.5 * serial_below_;
  }

  // Folds the calling thread's time per env of this step into the estimate.
  void measure(const core::ThreadPool::CallerTiming& timing, Index envs) {
    if (envs <= 0) return;
    double per_env = std::chrono::duration<double>(timing.end - timing.start).count() /
                     static_cast<double>(envs);
    if (seconds_per_env_ <= 0.0) {
      seconds_per_env_ = per_env;
      return;
    }
    // A sample is capped at 4x the estimate: a preempted step (milliseconds) must not send a
    // thousand tiny steps to the pool, while a real rise still passes within a few steps.
    per_env = std::min(per_env, 4.0 * seconds_per_env_);
    seconds_per_env_ = 0.75 * seconds_per_env_ + 0.25 * per_env;
  }

  static Index checked_size(Index n) {
    core::require(n >= 1 && n < (Index{1} << 31), "VecEnv: n = ", n,
                  " environments, expected 1 .. 2^31 - 1");
    return n;
  }

  // Envs [begin, end); an exception stops the chunk (the pool rethrows the lowest chunk's on the
  // caller: chunks are disjoint, so that is the lowest failing env's).
  void run_chunk(Index begin, Index end) {
    const core::KeepDenormals gradual_underflow;
    Index ended = 0;
    try {
      for (Index i = begin; i < end; ++i) {
        if (job_ == Job::reset)
          observation_column<E>(observations_, i) = start_episode(i);
        else if (active_ != nullptr && active_[i] == 0)
          stand_still(i);
        else
          ended += step_one(i) ? 1 : 0;
      }
    } catch (...) {
      ended_.fetch_add(ended, std::memory_order_relaxed);  // the episodes that did end
      throw;
    }
    ended_.fetch_add(ended, std::memory_order_relaxed);
  }

  typename E::Observation start_episode(Index i) {
    const auto u = static_cast<std::size_t>(i);
    return envs_[u]->reset(episode_seeds_[u].next_u64());
  }

  void stand_still(Index i) {
    const auto u = static_cast<std::size_t>(i);
    rewards_[i] = 0.0;
    terminated_[u] = 0;
    truncated_[u] = 0;
  }

  // Returns whether env i's episode ended (and a new one started).
  bool step_one(Index i) {
    const auto u = static_cast<std::size_t>(i);
    const typename E::Action action =
        Eigen::Map<const typename E::Action>(action_data_ + i * Index{act_dim});
    auto result = envs_[u]->step(action);
    rewards_[i] = result.reward;
    terminated_[u] = result.terminated ? 1 : 0;
    truncated_[u] = result.truncated ? 1 : 0;
    infos_[u] = result.info;
    episode_return_[u] += result.reward;
    ++episode_length_[u];
    if (result.terminated || result.truncated) {
      observation_column<E>(final_observations_, i) = result.observation;
      observation_column<E>(observations_, i) = start_episode(i);
      return true;
    }
    observation_column<E>(observations_, i) = result.observation;
    return false;
  }

  // The least work worth a claim (a compare-and-swap on a line the other thread may hold).
  static constexpr double min_chunk_time = 1e-6;  // s

  std::vector<std::unique_ptr<E>> envs_;  // Bullet-backed envs are neither copyable nor movable
  std::vector<core::Rng> episode_seeds_;
  Observations observations_;
  Observations final_observations_;
  Actions actions_;                      // a copy of step()'s actions when they are not doubles
  const double* action_data_ = nullptr;  // this step's actions, act_dim x n column-major
  const char* active_ = nullptr;         // this step's activity flags; nullptr: all step
  Eigen::VectorXd rewards_;
  std::vector<char> terminated_;
  std::vector<char> truncated_;
  std::vector<Info> infos_;
  std::vector<double> episode_return_;
  std::vector<int> episode_length_;
  std::vector<EpisodeRecord<Info>> finished_;

  int threads_ = 1;
  double serial_below_ = 20e-6;  // s
  double seconds_per_env_ = 0.0;
  bool last_step_parallel_ = false;
  std::uint64_t serial_steps_ = 0;
  Job job_ = Job::reset;
  std::atomic<Index> ended_{0};             // episodes that ended in the current step
  std::unique_ptr<core::ThreadPool> pool_;  // last member: its threads stop before the rest goes
};

}  // namespace nasrl::env
