#pragma once
// The second half of a PPO iteration: K epochs of minibatches cut from the rollout, each one
// Adam step on the clipped PPO loss of every architecture's slice, the value loss and the
// log-stds (gradients averaged over ranks when distributed, clipped to max_grad_norm). Reads and
// updates a TrainerState; its own buffers are sized once.

#include <algorithm>
#include <array>
#include <cmath>
#include <concepts>
#include <functional>
#include <sstream>
#include <vector>

#include "nasrl/core/adam.hpp"
#include "nasrl/core/communicator.hpp"
#include "nasrl/core/error.hpp"
#include "nasrl/core/param.hpp"
#include "nasrl/nn/layer.hpp"
#include "nasrl/rl/iteration_log.hpp"
#include "nasrl/rl/ppo_loss.hpp"
#include "nasrl/rl/trainer_state.hpp"

namespace nasrl::rl {

// Thrown when a loss or gradient becomes non-finite; the message names the iteration.
class TrainingDiverged : public Error {
 public:
  using Error::Error;
};

// Actors whose largest gradients can be exchanged in factored form (GhnActor).
template <class Actor>
concept FactorsGradients = requires(Actor& actor, const Actor& const_actor,
                                    core::Communicator& comm) {
  actor.factor_gradients(true);
  actor.exchange_factored_gradients(comm);
  { const_actor.factors_gradients() } -> std::convertible_to<bool>;
  { const_actor.values_gathered() } -> std::convertible_to<std::size_t>;
};

// Actors whose policies' gradients flow into shared parameters that accumulate() computes
// (GhnActor: the GHN). An actor says it has none with `static constexpr bool shares_gradients =
// false` (FixedActor); without the member it is assumed to have them.
template <class Actor>
concept SharesGradients = !requires {
  Actor::shares_gradients;
}
|| Actor::shares_gradients;

template <class State>
class PpoUpdate {
  using Scalar = typename State::ScalarType;
  using Actor = typename State::ActorType;
  static constexpr int obs_dim = State::obs_dim;
  static constexpr int act_dim = State::act_dim;
  static constexpr int critic_in = State::critic_in;

 public:
  // Sees each architecture's slice of a minibatch (critic inputs: normalised observations, then
  // architecture features) right before its policy loss; for inspection and tests.
  using SliceObserver = std::function<void(std::size_t group, const Batch<Scalar, critic_in>&)>;

  explicit PpoUpdate(const State& s) {
    mb_values_.resize(1, s.rollout.minibatch_size());
    group_.resize(s.groups);
  }

  void observe_slices(SliceObserver observer) { slice_observer_ = std::move(observer); }

  // The epochs over s.rollout (advantages computed); the loss statistics averaged over updates.
  IterationStats optimise(State& s) {
    const PpoLossConfig loss_config = s.config.loss();
    auto& rollout = s.rollout;
    rollout.begin_epochs();
    // Gradients start at zero; each Adam step zeroes them again in its pass over memory.
    core::zero_grad(s.actor, s.critic, s.log_std);
    IterationStats stats;
    PpoLossStats sum;
    double grad_norm_sum = 0;
    int updates = 0;
    for (int epoch = 0; epoch < s.config.epochs; ++epoch) {
      rollout.shuffle(s.rng);
      for (int j = 0; j < s.config.minibatches; ++j) {
        rollout.gather(j, s.config.normalize_advantages);
        PpoLossStats minibatch;
        if (slice_observer_)
          for (std::size_t m = 0; m < s.groups; ++m)
            slice_observer_(m, rollout.mb_inputs.middleCols(static_cast<Index>(m) * rollout.slice(),
                                                            rollout.slice()));
        // After a step the actor estimates all policies again (HyperPPO: one batched GHN pass on
        // the pool; the first minibatch uses begin_iteration's); the architectures' losses and
        // policy backward passes are independent and run in parallel; the GHN backward (shared
        // gradients, its decoder pass on the pool) runs with the critic as one more task.
        if (updates > 0) s.actor.refresh(s.pool);
        double value_loss = 0;
        const auto critic_step = [&] {
          mb_values_ = s.critic.forward(rollout.mb_inputs);
          value_loss =
              ppo_value_loss(loss_config, mb_values_, rollout.mb_old_values, rollout.mb_returns,
                             static_cast<double>(rollout.minibatch_size()), d_values_);
          nn::backward_params(s.critic, d_values_);
        };
        // An actor without shared gradients has nothing to accumulate: the critic is one more
        // task beside the policies. Otherwise it runs beside the actor's accumulation.
        constexpr bool critic_beside_policies = !SharesGradients<Actor>;
        s.pool.parallel_for(s.groups + (critic_beside_policies ? 1 : 0), [&](std::size_t m) {
          if (m == s.groups)
            critic_step();
          else
            policy_loss_of(s, m, loss_config);
        });
        for (std::size_t m = 0; m < s.groups; ++m) {
          minibatch += group_[m].stats;
          s.log_std.of(s.actor.architecture_id(m)).grad += group_[m].d_log_std;
        }
        if constexpr (critic_beside_policies)
          s.actor.accumulate(s.pool, [] {});
        else
          s.actor.accumulate(s.pool, critic_step);
        minibatch.value_loss = value_loss;
        if (s.distributed()) average_over_ranks(s, minibatch);
        const double norm =
            clipper_.clip(s.pool, s.config.max_grad_norm, s.actor, s.critic, s.log_std);
        const double loss = minibatch.total(loss_config);
        if (!std::isfinite(loss) || !std::isfinite(norm)) {
          std::ostringstream message;
          message << "Trainer: non-finite " << (std::isfinite(loss) ? "gradient norm" : "loss")
                  << " (loss " << loss << ", gradient norm " << norm << ") at iteration "
                  << s.iteration + 1 << ", epoch " << epoch + 1 << ", minibatch " << j + 1
                  << "; training stopped, the last checkpoint is kept";
          throw TrainingDiverged(message.str());
        }
        s.adam.step_and_zero_grad(s.pool, s.actor, s.critic, s.log_std);
        if (s.config.kl_adaptive) adapt_learning_rate(s, minibatch.approx_kl);
        sum += minibatch;
        grad_norm_sum += norm;
        ++updates;
      }
    }
    const double n = updates;
    stats.policy_loss = sum.policy_loss / n;
    stats.value_loss = sum.value_loss / n;
    stats.entropy = sum.entropy / n;
    stats.approx_kl = sum.approx_kl / n;
    stats.clip_fraction = sum.clip_fraction / n;
    stats.grad_norm = grad_norm_sum / n;
    stats.learning_rate = s.adam.learning_rate();
    return stats;
  }

 private:
  // The actor's parameters that the all-reduce averages (all of them unless it factors some).
  struct AllreducedActorParams {
    Actor& actor;
    template <class F>
    void visit_params(F&& f) {
      actor.visit_allreduced_params(f);
    }
  };

  // Gradients, and the minibatch's statistics (so that KL-adaptive rates stay equal), averaged
  // over the ranks.
  void average_over_ranks(State& s, PpoLossStats& minibatch) {
    s.communicate([&](core::Communicator& comm) {
      if constexpr (FactorsGradients<Actor>) {
        if (s.actor.factors_gradients()) s.actor.exchange_factored_gradients(comm);
        AllreducedActorParams actor_params{s.actor};
        s.averager.average(comm, actor_params, s.critic, s.log_std);
      } else {
        s.averager.average(comm, s.actor, s.critic, s.log_std);
      }
      std::array<double, 5> values{minibatch.policy_loss, minibatch.value_loss, minibatch.entropy,
                                   minibatch.approx_kl, minibatch.clip_fraction};
      core::allreduce_mean(comm, values);
      minibatch = PpoLossStats{values[0], values[1], values[2], values[3], values[4]};
    });
  }

  // Policy part of the loss for architecture m's slice of the minibatch, into group_[m].
  void policy_loss_of(State& s, std::size_t m, const PpoLossConfig& loss_config) {
    GroupWork& work = group_[m];
    const auto& rollout = s.rollout;
    const Index begin = static_cast<Index>(m) * rollout.slice();
    auto& policy = s.actor.policy(m);
    work.mean =
        policy.forward(rollout.mb_inputs.topRows(obs_dim).middleCols(begin, rollout.slice()));
    work.actions = rollout.mb_actions.middleCols(begin, rollout.slice());
    work.d_log_std.setZero(act_dim);
    work.stats = ppo_policy_loss(
        loss_config, work.mean, work.actions, s.log_std.of(s.actor.architecture_id(m)).value,
        rollout.mb_old_log_probs.segment(begin, rollout.slice()),
        rollout.mb_advantages.segment(begin, rollout.slice()),
        static_cast<double>(rollout.minibatch_size()), work.d_mean, work.d_log_std);
    nn::backward_params(policy, work.d_mean);
  }

  // rl_games' KL-adaptive rule, per minibatch.
  static void adapt_learning_rate(State& s, double kl) {
    double lr = s.adam.learning_rate();
    if (kl > 2.0 * s.config.target_kl)
      lr = std::max(lr / 1.5, s.config.min_learning_rate);
    else if (kl < 0.5 * s.config.target_kl)
      lr = std::min(lr * 1.5, s.config.max_learning_rate);
    s.adam.set_learning_rate(lr);
  }

  // Per-architecture results of the parallel part of a minibatch.
  struct GroupWork {
    Batch<Scalar> mean, actions, d_mean;
    Vector<Scalar> d_log_std;
    PpoLossStats stats;
  };
  std::vector<GroupWork> group_;
  Batch<Scalar, 1> mb_values_;  // the critic's output, a 1 x minibatch batch
  Batch<Scalar, 1> d_values_;
  core::GradNormClipper clipper_;
  SliceObserver slice_observer_;
};

}  // namespace nasrl::rl
