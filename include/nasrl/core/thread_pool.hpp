#pragma once
// ThreadPool: a fixed set of worker threads, created once, for data-parallel loops inside a
// training step. parallel_for(n, task) runs task(i) for every i in [0, n) on the workers and the
// calling thread and returns when all are done; the exception of the lowest failing index is
// rethrown on the caller. Which thread runs which index does not matter to results as long as
// tasks write disjoint data, so results are the same for any thread count.

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <exception>
#include <functional>
#include <mutex>
#include <optional>
#include <thread>
#include <utility>
#include <vector>

#include "nasrl/core/denormals.hpp"
#include "nasrl/core/error.hpp"

namespace nasrl::core {

// Denormals::flush: every task runs with subnormal numbers flushed to zero (FlushDenormals), on
// the workers and on the calling thread alike, so results do not depend on which thread ran it.
enum class Denormals { keep, flush };

class ThreadPool {
 public:
  explicit ThreadPool(int threads, Denormals denormals = Denormals::keep)
      : flush_(denormals == Denormals::flush) {
    require(threads >= 1, "ThreadPool: threads = ", threads, ", expected >= 1");
    workers_.reserve(static_cast<std::size_t>(threads - 1));
    for (int t = 1; t < threads; ++t) workers_.emplace_back([this] { work(); });
  }
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;
  ~ThreadPool() {
    {
      std::lock_guard lock(mutex_);
      stopping_ = true;
      ++generation_;
    }
    wake_.notify_all();
    for (auto& worker : workers_) worker.join();
  }

  [[nodiscard]] int size() const { return static_cast<int>(workers_.size()) + 1; }

  template <class Task>
  void parallel_for(std::size_t count, Task&& task) {
    if (count == 0) return;
    std::optional<FlushDenormals> flush;
    if (flush_) flush.emplace();
    if (workers_.empty() || count == 1) {
      for (std::size_t i = 0; i < count; ++i) task(i);
      return;
    }
    const std::function<void(std::size_t)> run = std::ref(task);
    {
      std::lock_guard lock(mutex_);
      task_ = &run;
      count_ = count;
      next_.store(0, std::memory_order_relaxed);
      error_ = nullptr;
      error_index_ = count;
      busy_ = static_cast<int>(workers_.size());
      ++generation_;
    }
    wake_.notify_all();
    drain();
    std::unique_lock lock(mutex_);
    done_.wait(lock, [&] { return busy_ == 0; });
    task_ = nullptr;
    if (error_) std::rethrow_exception(std::exchange(error_, nullptr));
  }

 private:
  void drain() {
    for (;;) {
      const std::size_t i = next_.fetch_add(1, std::memory_order_relaxed);
      if (i >= count_) return;
      try {
        (*task_)(i);
      } catch (...) {
        std::lock_guard lock(mutex_);
        if (i < error_index_) {
          error_index_ = i;
          error_ = std::current_exception();
        }
      }
    }
  }

  void work() {
    std::optional<FlushDenormals> flush;
    if (flush_) flush.emplace();
    std::size_t seen = 0;
    for (;;) {
      {
        std::unique_lock lock(mutex_);
        wake_.wait(lock, [&] { return generation_ != seen; });
        seen = generation_;
        if (stopping_) return;
      }
      drain();
      {
        std::lock_guard lock(mutex_);
        --busy_;
      }
      done_.notify_one();
    }
  }

  std::mutex mutex_;
  std::condition_variable wake_;
  std::condition_variable done_;
  const std::function<void(std::size_t)>* task_ = nullptr;
  std::size_t count_ = 0;
  std::atomic<std::size_t> next_{0};
  std::exception_ptr error_;
  std::size_t error_index_ = 0;
  int busy_ = 0;
  std::size_t generation_ = 0;
  bool stopping_ = false;
  const bool flush_;
  std::vector<std::thread> workers_;  // last: started after, joined before the rest
};

}  // namespace nasrl::core
