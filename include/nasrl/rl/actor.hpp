#pragma once
// Actors are the policy side of a PPO trainer. The trainer asks an actor for `groups()`
// policies per iteration (one per architecture), each acting on a contiguous chunk of the
// environments. FixedActor is regular PPO: one policy whose own parameters are trained; the
// policy is any nn::Layer (DynamicMlp by default, or a sparse layer stack, a DARTS supernet...).
// (HyperPPO's GhnActor, in hyper_ppo.hpp, estimates its policies with a graph hypernetwork.)
//
// Actor interface used by rl::Trainer:
//   groups(), begin_iteration(rng, pool) (the iteration's policies, ready to act), policy(m),
//   architecture_id(m), critic_features(m, out), refresh(pool) after each optimiser step but
//   an iteration's last (the policies again, from the stepped parameters), accumulate(pool,
//   beside) after the policies' backward (runs beside() once, on the pool if the actor has
//   parallel work of its own),
//   visit_params(f) over the trainable parameters, save(writer, prefix), load(reader, prefix).

#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "nasrl/core/checkpoint.hpp"
#include "nasrl/core/param.hpp"
#include "nasrl/core/rng.hpp"
#include "nasrl/core/thread_pool.hpp"
#include "nasrl/nn/dynamic_mlp.hpp"
#include "nasrl/nn/layer.hpp"

namespace nasrl::rl {

template <class Scalar, nn::Layer Policy = nn::DynamicMlp<Scalar, nn::Relu>>
class FixedActor {
 public:
  using PolicyType = Policy;
  static constexpr bool per_architecture_std = false;  // may use VSD
  static constexpr int critic_feature_dim = 0;
  static constexpr bool shares_gradients = false;  // accumulate() has nothing to do

  // A ReLU MLP with the PPO convention: orthogonal init with gain sqrt(2), 0.01 for the mean.
  FixedActor(Index obs_dim, const std::vector<Index>& hidden, Index act_dim,
             core::Rng& rng) requires std::same_as<Policy, nn::DynamicMlp<Scalar, nn::Relu>>
      : policy_(obs_dim, hidden, act_dim) {
    policy_.init_orthogonal(rng, std::sqrt(2.0), 0.01);
  }

  // Any policy, already initialised by the caller; `name` appears in description().
  explicit FixedActor(Policy policy, std::string name = {})
      : policy_(std::move(policy)), name_(std::move(name)) {
    if (name_.empty())
      name_ = "fixed policy (" + std::to_string(core::num_params(policy_)) + " parameters)";
  }

  [[nodiscard]] std::size_t groups() const { return 1; }
  void begin_iteration(core::Rng&, core::ThreadPool&) {}
  Policy& policy(std::size_t) { return policy_; }
  const Policy& policy(std::size_t) const { return policy_; }
  [[nodiscard]] std::size_t architecture_id(std::size_t) const { return 0; }
  template <class Out>
  void critic_features(std::size_t, Out&&) const {}
  void refresh(core::ThreadPool&) {}
  template <class Beside>
  void accumulate(core::ThreadPool&, Beside&& beside) {
    beside();
  }

  template <class F>
  void visit_params(F&& f) {
    policy_.visit_params(f);
  }

  void save(core::CheckpointWriter& writer, const std::string& prefix) {
    writer.add_params(prefix + "/policy", policy_);
  }
  void load(const core::CheckpointReader& reader, const std::string& prefix) {
    reader.read_params(prefix + "/policy", policy_);
  }

  [[nodiscard]] std::string description() const {
    if constexpr (requires { policy_.hidden_widths(); }) {
      if (name_.empty()) {
        std::string text;
        for (Index w : policy_.hidden_widths())
          text += (text.empty() ? "" : "-") + std::to_string(w);
        return "fixed MLP " + (text.empty() ? std::string("(linear)") : text);
      }
    }
    return name_;
  }

 private:
  Policy policy_;
  std::string name_;
};

}  // namespace nasrl::rl
