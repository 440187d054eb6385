#pragma once
// Adam with bias correction and optional decoupled weight decay, global gradient-norm clipping,
// and learning-rate schedules. All work on any number of HasParams models at once. Each
// parameter's step uses learning_rate * param.learning_rate_scale.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <deque>
#include <string>
#include <type_traits>
#include <unordered_map>
#include <utility>
#include <vector>

#include "nasrl/core/error.hpp"
#include "nasrl/core/param.hpp"
#include "nasrl/core/thread_pool.hpp"

namespace nasrl::core {

struct AdamConfig {
  double learning_rate = 3e-4;
  double beta1 = 0.9;
  double beta2 = 0.999;
  double epsilon = 1e-6;
  double weight_decay = 0.0;  // decoupled (AdamW): value -= lr * weight_decay * value
};

inline void validate(const AdamConfig& config) {
  require(config.learning_rate >= 0 && std::isfinite(config.learning_rate),
          "AdamConfig: learning_rate = ", config.learning_rate, ", expected a finite value >= 0");
  require(config.beta1 >= 0 && config.beta1 < 1, "AdamConfig: beta1 = ", config.beta1,
          ", expected 0 <= beta1 < 1");
  require(config.beta2 >= 0 && config.beta2 < 1, "AdamConfig: beta2 = ", config.beta2,
          ", expected 0 <= beta2 < 1");
  require(config.epsilon > 0, "AdamConfig: epsilon = ", config.epsilon, ", expected > 0");
  require(config.weight_decay >= 0, "AdamConfig: weight_decay = ", config.weight_decay,
          ", expected >= 0");
}

namespace detail {
// The pool versions below split every parameter into fixed chunks, so that the split, and with
// it every result, does not depend on the thread count: emit(param, first, last) per chunk.
inline constexpr Index param_chunk = Index{1} << 18;
template <class Emit, class... Models>
void for_each_param_chunk(Emit&& emit, Models&... models) {
  (models.visit_params([&](auto& param) {
    for (Index begin = 0; begin < param.size(); begin += param_chunk)
      emit(param, begin, std::min<Index>(param.size(), begin + param_chunk));
  }),
   ...);
}
}  // namespace detail

// Adam's first and second moments of one parameter, in the parameter's shape.
template <class Scalar>
struct AdamMoments {
  Matrix<Scalar> m;
  Matrix<Scalar> v;
};

// Adam keeps the moments itself, one pair per parameter object (keyed by its address, as
// PyTorch keys optimiser state by tensor), made at zero when a parameter is first stepped. Models
// must therefore stay where they are between steps; parameters that only take part in some steps
// (VSD's per-architecture log-stds) keep their moments in between.
class Adam {
 public:
  explicit Adam(AdamConfig config = {}) : config_(config) { validate(config_); }

  // One update of every parameter of every model from its accumulated gradient.
  template <class... Models>
  void step(Models&... models) {
    ++steps_;
    const Corrections c = corrections();
    (models.visit_params([&](auto& p) { update(p, moments_of(p), 0, p.size(), c, false); }), ...);
  }

  // step() that also zeroes every gradient in the same pass over memory, for loops that
  // accumulate fresh gradients after each step.
  template <class... Models>
  void step_and_zero_grad(Models&... models) {
    ++steps_;
    const Corrections c = corrections();
    (models.visit_params([&](auto& p) { update(p, moments_of(p), 0, p.size(), c, true); }), ...);
  }

  // step_and_zero_grad with the elements split over a thread pool (the update is element-wise,
  // so the result does not depend on the thread count).
  template <class... Models>
  void step_and_zero_grad(ThreadPool& pool, Models&... models) {
    ++steps_;
    const Corrections c = corrections();
    tasks_.clear();
    detail::for_each_param_chunk(
        [&](auto& param, Index first, Index last) {
          using P = std::remove_reference_t<decltype(param)>;
          // Looked up (and made) here, on this thread: the pool threads only update arrays.
          tasks_.push_back({&param, &moments_of(param), &Adam::update_erased<P>, first, last});
        },
        models...);
    pool.parallel_for(tasks_.size(), [&](std::size_t i) {
      const Task& task = tasks_[i];
      (this->*task.update)(task.param, task.moments, task.first, task.last, c);
    });
  }

  // The moments of `param`, made at zero if it has none yet (checkpoints read and write them).
  template <class P>
  AdamMoments<typename P::scalar_type>& moments_of(const P& param) {
    using S = typename P::scalar_type;
    auto& table = table_of<S>();
    const auto [slot, made] = table.index.try_emplace(&param, table.moments.size());
    if (made)
      table.moments.push_back(AdamMoments<S>{Matrix<S>::Zero(param.rows(), param.cols()),
                                             Matrix<S>::Zero(param.rows(), param.cols())});
    AdamMoments<S>& moments = table.moments[slot->second];
    require(moments.m.rows() == param.rows() && moments.m.cols() == param.cols(),
            "Adam: a parameter is ", param.rows(), "x", param.cols(), " but its moments are ",
            moments.m.rows(), "x", moments.m.cols(),
            " (a model rebuilt in place of another needs Adam::clear_moments())");
    return moments;
  }
  // nullptr when `param` has never been stepped.
  template <class P>
  [[nodiscard]] const AdamMoments<typename P::scalar_type>* find_moments(const P& param) const {
    const auto& table = table_of<typename P::scalar_type>();
    const auto slot = table.index.find(&param);
    return slot == table.index.end() ? nullptr : &table.moments[slot->second];
  }
  // Forgets every parameter's moments (the step count stays).
  void clear_moments() {
    floats_ = {};
    doubles_ = {};
  }

  void set_learning_rate(double learning_rate) {
    require(learning_rate >= 0 && std::isfinite(learning_rate),
            "Adam::set_learning_rate: ", learning_rate, ", expected a finite value >= 0");
    config_.learning_rate = learning_rate;
  }
  [[nodiscard]] double learning_rate() const { return config_.learning_rate; }
  [[nodiscard]] const AdamConfig& config() const { return config_; }
  [[nodiscard]] std::int64_t steps() const { return steps_; }
  void set_steps(std::int64_t steps) {
    require(steps >= 0, "Adam::set_steps: ", steps, ", expected >= 0");
    steps_ = steps;
  }

 private:
  struct Corrections {
    double first;
    double second;
  };
  [[nodiscard]] Corrections corrections() const {
    return {1.0 - std::pow(config_.beta1, static_cast<double>(steps_)),
            1.0 - std::pow(config_.beta2, static_cast<double>(steps_))};
  }

  // A deque, so that a moment pair stays where it is while others are added.
  template <class S>
  struct MomentTable {
    std::unordered_map<const void*, std::size_t> index;
    std::deque<AdamMoments<S>> moments;
  };
  template <class S>
  MomentTable<S>& table_of() {
    return const_cast<MomentTable<S>&>(std::as_const(*this).table_of<S>());
  }
  template <class S>
  const MomentTable<S>& table_of() const {
    static_assert(std::is_same_v<S, float> || std::is_same_v<S, double>,
                  "Adam: parameters are float or double");
    if constexpr (std::is_same_v<S, float>)
      return floats_;
    else
      return doubles_;
  }

  // One pass per cache-sized chunk: the moment, value and gradient arrays are each read once
  // from memory (the GHN's 8.4 M-entry decoder makes this loop memory-bound).
  template <class P, class S = typename P::scalar_type>
  void update(P& param, AdamMoments<S>& moments, Index first, Index last, Corrections c,
              bool zero_grad) {
    require(param.learning_rate_scale >= 0 && std::isfinite(param.learning_rate_scale),
            "Adam: a parameter has learning_rate_scale ", param.learning_rate_scale,
            ", expected a finite value >= 0");
    update_arrays(Arrays<typename P::scalar_type>{param.value.data(), param.grad.data(),
                                                  moments.m.data(), moments.v.data()},
                  first, last, config_.learning_rate * param.learning_rate_scale, c, zero_grad);
  }

  template <class S>
  struct Arrays {
    S* value;
    S* grad;
    S* m;
    S* v;
  };

  // The update itself, on raw arrays: one instantiation per scalar type, whatever the shapes.
  template <class S>
  void update_arrays(Arrays<S> arrays, Index first, Index last, double learning_rate, Corrections c,
                     bool zero_grad) const {
    using Chunk = Eigen::Map<Eigen::Array<S, Eigen::Dynamic, 1>>;
    const S b1 = static_cast<S>(config_.beta1);
    const S b2 = static_cast<S>(config_.beta2);
    const S step_size = static_cast<S>(learning_rate / c.first);
    const S inv_root_correction2 = static_cast<S>(1.0 / std::sqrt(c.second));
    const S epsilon = static_cast<S>(config_.epsilon);
    const S decay = static_cast<S>(1.0 - learning_rate * config_.weight_decay);
    constexpr Index chunk = 1024;
    for (Index begin = first; begin < last; begin += chunk) {
      const Index n = std::min(chunk, last - begin);
      Chunk grad(arrays.grad + begin, n);
      Chunk m(arrays.m + begin, n);
      Chunk v(arrays.v + begin, n);
      Chunk value(arrays.value + begin, n);
      m = b1 * m + (S(1) - b1) * grad;
      v = b2 * v + (S(1) - b2) * grad.square();
      if (config_.weight_decay > 0) value *= decay;
      value -= step_size * m / (v.sqrt() * inv_root_correction2 + epsilon);
      if (zero_grad) grad.setZero();
    }
  }

  template <class P>
  void update_erased(void* param, void* moments, Index first, Index last, Corrections c) {
    update(*static_cast<P*>(param), *static_cast<AdamMoments<typename P::scalar_type>*>(moments),
           first, last, c, true);
  }

  struct Task {
    void* param;
    void* moments;
    void (Adam::*update)(void*, void*, Index, Index, Corrections);
    Index first;
    Index last;
  };

  AdamConfig config_;
  std::int64_t steps_ = 0;
  MomentTable<float> floats_;
  MomentTable<double> doubles_;
  std::vector<Task> tasks_;  // reused: no allocation once it has grown
};

// Gradient-norm clipping over a thread pool, with buffers kept between calls (no allocation once
// warm). The norm sums fixed chunks of every gradient in chunk order, so it does not depend on the
// thread count (a gradient within one chunk is one term, as a whole-array sum).
class GradNormClipper {
 public:
  // Euclidean norm of all gradients of all models together.
  template <class... Models>
  double norm(ThreadPool& pool, Models&... models) {
    tasks_.clear();
    detail::for_each_param_chunk(
        [&](auto& param, Index first, Index last) {
          using S = typename std::remove_reference_t<decltype(param)>::scalar_type;
          tasks_.push_back({param.grad.data(), first, last, &squared_norm_of<S>, &scale_of<S>});
        },
        models...);
    partial_.resize(tasks_.size());
    pool.parallel_for(tasks_.size(), [&](std::size_t i) {
      const Task& task = tasks_[i];
      partial_[i] = task.squared_norm(task.data, task.first, task.last);
    });
    double sum = 0;
    for (double part : partial_) sum += part;
    return std::sqrt(sum);
  }

  // Scales all gradients so that their global norm is at most max_norm; returns the norm before
  // clipping (a non-finite norm is returned unchanged and nothing is scaled, so callers can stop).
  template <class... Models>
  double clip(ThreadPool& pool, double max_norm, Models&... models) {
    require(max_norm > 0, "clip_grad_norm: max_norm = ", max_norm, ", expected > 0");
    const double total = norm(pool, models...);
    if (std::isfinite(total) && total > max_norm) {
      const double factor = max_norm / (total + 1e-12);
      pool.parallel_for(tasks_.size(), [&](std::size_t i) {
        const Task& task = tasks_[i];
        task.scale(task.data, task.first, task.last, factor);
      });
    }
    return total;
  }

 private:
  // Through flat arrays: one instantiation per scalar type, whatever the parameter shapes.
  template <class S>
  static double squared_norm_of(void* data, Index first, Index last) {
    return static_cast<double>(Eigen::Map<const Eigen::Array<S, Eigen::Dynamic, 1>>(
                                   static_cast<S*>(data) + first, last - first)
                                   .square()
                                   .sum());
  }
  template <class S>
  static void scale_of(void* data, Index first, Index last, double factor) {
    Eigen::Map<Eigen::Array<S, Eigen::Dynamic, 1>>(static_cast<S*>(data) + first, last - first) *=
        static_cast<S>(factor);
  }
  struct Task {
    void* data;
    Index first;
    Index last;
    double (*squared_norm)(void*, Index, Index);
    void (*scale)(void*, Index, Index, double);
  };
  std::vector<Task> tasks_;
  std::vector<double> partial_;
};

// The same on the calling thread, for code outside a training loop.
template <class... Models>
double global_grad_norm(Models&... models) {
  ThreadPool serial(1);
  return GradNormClipper{}.norm(serial, models...);
}
template <class... Models>
double clip_grad_norm(double max_norm, Models&... models) {
  ThreadPool serial(1);
  return GradNormClipper{}.clip(serial, max_norm, models...);
}

enum class Schedule { constant, linear };

// Learning rate as a function of training progress in [0, 1].
struct LearningRateSchedule {
  Schedule kind = Schedule::constant;
  double initial = 3e-4;
  double final = 0.0;  // linear: reached at progress 1

  [[nodiscard]] double at(double progress) const {
    require(progress >= 0 && progress <= 1 + 1e-12,
            "LearningRateSchedule::at: progress = ", progress, ", expected a value in [0, 1]");
    if (kind == Schedule::constant) return initial;
    return initial + (final - initial) * std::min(progress, 1.0);
  }
};

inline std::string to_string(Schedule schedule) {
  return schedule == Schedule::constant ? "constant" : "linear";
}

inline Schedule schedule_from_string(const std::string& text) {
  if (text == "constant") return Schedule::constant;
  if (text == "linear") return Schedule::linear;
  fail("schedule '", text, "' is unknown, expected 'constant' or 'linear'");
}

}  // namespace nasrl::core
