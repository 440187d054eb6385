#pragma once
// Rollout: the samples of one PPO iteration and the minibatches cut from them, kept apart from
// the trainer that fills and consumes them. Sample (t, env) of a T-step rollout over N envs is
// column t * N + env of the per-sample batches; per-step scalars are T x N. The N envs form M
// contiguous groups (one per architecture, M = 1 for PPO), and every minibatch holds an equal
// slice of every group's samples: group m occupies columns [m * slice, (m + 1) * slice).
// All storage is sized at construction.

#include <algorithm>
#include <cmath>
#include <vector>

#include "nasrl/core/rng.hpp"
#include "nasrl/core/types.hpp"
#include "nasrl/rl/gae.hpp"

namespace nasrl::rl {

template <class Scalar>
class Rollout {
 public:
  // input_rows: the critic's input size (normalised observation and architecture features).
  Rollout(Index input_rows, Index act_dim, int steps, Index envs, std::size_t groups,
          int minibatches)
      : steps_(steps),
        envs_(envs),
        groups_(groups),
        chunk_(envs / static_cast<Index>(groups)),
        slice_(static_cast<Index>(steps) * chunk_ / minibatches),
        minibatch_(slice_ * static_cast<Index>(groups)) {
    const Index samples = static_cast<Index>(steps) * envs;
    inputs.resize(input_rows, samples);
    actions.resize(act_dim, samples);
    for (auto* m : {&log_probs, &values, &rewards, &next_values, &ends, &advantages, &returns})
      m->setZero(steps, envs);
    mb_inputs.resize(input_rows, minibatch_);
    mb_actions.resize(act_dim, minibatch_);
    for (auto* v : {&mb_old_log_probs, &mb_advantages, &mb_returns, &mb_old_values})
      v->resize(minibatch_);
    group_samples_.assign(groups, std::vector<Index>(static_cast<std::size_t>(steps * chunk_)));
  }

  [[nodiscard]] Index envs_per_group() const { return chunk_; }
  [[nodiscard]] Index slice() const { return slice_; }
  [[nodiscard]] Index minibatch_size() const { return minibatch_; }

  void compute_advantages(double gamma, double lambda) {
    gae(rewards, values, next_values, ends, gamma, lambda, advantages, returns);
  }

  // Every group's samples in rollout order, before the first epoch's shuffle.
  void begin_epochs() {
    for (std::size_t m = 0; m < groups_; ++m) {  // sample (t, env) of group m as t * N + env
      auto& samples = group_samples_[m];
      std::size_t k = 0;
      for (Index t = 0; t < steps_; ++t)
        for (Index i = 0; i < chunk_; ++i)
          samples[k++] = t * envs_ + static_cast<Index>(m) * chunk_ + i;
    }
  }

  // A new order of every group's samples for the next epoch.
  void shuffle(core::Rng& rng) {
    for (auto& samples : group_samples_) rng.shuffle(samples.begin(), samples.end());
  }

  // Minibatch j of the current order into the mb_ storage; advantages normalised over the
  // minibatch when asked.
  void gather(int j, bool normalize_advantages) {
    const Index input_rows = inputs.rows();
    const Index act_dim = actions.rows();
    for (std::size_t m = 0; m < groups_; ++m) {
      const auto& samples = group_samples_[m];
      for (Index k = 0; k < slice_; ++k) {
        const Index sample = samples[static_cast<std::size_t>(j * slice_ + k)];
        const Index t = sample / envs_;
        const Index i = sample % envs_;
        const Index column = static_cast<Index>(m) * slice_ + k;
        std::copy_n(inputs.col(sample).data(), input_rows, mb_inputs.col(column).data());
        std::copy_n(actions.col(sample).data(), act_dim, mb_actions.col(column).data());
        mb_old_log_probs[column] = log_probs(t, i);
        mb_advantages[column] = advantages(t, i);
        mb_returns[column] = returns(t, i);
        mb_old_values[column] = values(t, i);
      }
    }
    if (normalize_advantages && minibatch_ > 1) {
      double sum = 0;
      for (Index k = 0; k < minibatch_; ++k) sum += mb_advantages[k];
      const double mean = sum / static_cast<double>(minibatch_);
      double squares = 0;
      for (Index k = 0; k < minibatch_; ++k)
        squares += (mb_advantages[k] - mean) * (mb_advantages[k] - mean);
      const double std = std::sqrt(squares / static_cast<double>(minibatch_ - 1));
      for (Index k = 0; k < minibatch_; ++k)
        mb_advantages[k] = (mb_advantages[k] - mean) / (std + 1e-8);
    }
  }

  // Per sample (columns t * N + env).
  Batch<Scalar> inputs;
  Batch<Scalar> actions;
  // Per step and env (T x N).
  Eigen::MatrixXd log_probs, values, rewards, next_values, ends, advantages, returns;
  // The current minibatch.
  Batch<Scalar> mb_inputs;
  Batch<Scalar> mb_actions;
  Eigen::VectorXd mb_old_log_probs, mb_advantages, mb_returns, mb_old_values;

 private:
  int steps_;
  Index envs_;
  std::size_t groups_;
  Index chunk_;      // envs per group
  Index slice_;      // samples per group per minibatch
  Index minibatch_;  // samples per minibatch
  std::vector<std::vector<Index>> group_samples_;
};

}  // namespace nasrl::rl
