#pragma once
// Actors are the policy side of a PPO trainer. The trainer asks an actor for `groups()`
// policies per iteration (one per architecture), each acting on a contiguous chunk of the
// environments. FixedActor is regular PPO: one policy whose own parameters are trained.
// (HyperPPO's GhnActor, in hyper_ppo.hpp, estimates its policies with a graph hypernetwork.)
//
// Actor interface used by rl::Trainer:
//   groups(), begin_iteration(rng), policy(m), architecture_id(m), critic_features(m, out),
//   refresh(m) before each minibatch loss, accumulate(m) after the policy's backward,
//   visit_params(f) over the trainable parameters, save(writer, prefix), load(reader, prefix).

#include <cmath>
#include <string>
#include <vector>

#include "nasrl/core/checkpoint.hpp"
#include "nasrl/core/rng.hpp"
#include "nasrl/nn/dynamic_mlp.hpp"

namespace nasrl::rl {

template <class Scalar>
class FixedActor {
 public:
  using Policy = nn::DynamicMlp<Scalar, nn::Relu>;
  static constexpr bool per_architecture_std = false;  // may use VSD
  static constexpr int critic_feature_dim = 0;

  FixedActor(Index obs_dim, const std::vector<Index>& hidden, Index act_dim, core::Rng& rng)
      : policy_(obs_dim, hidden, act_dim) {
    // The PPO convention: orthogonal init with gain sqrt(2), 0.01 for the action mean.
    policy_.init_orthogonal(rng, std::sqrt(2.0), 0.01);
  }

  [[nodiscard]] std::size_t groups() const { return 1; }
  void begin_iteration(core::Rng&) {}
  Policy& policy(std::size_t) { return policy_; }
  const Policy& policy(std::size_t) const { return policy_; }
  [[nodiscard]] std::size_t architecture_id(std::size_t) const { return 0; }
  template <class Out>
  void critic_features(std::size_t, Out&&) const {}
  void refresh(std::size_t) {}
  void accumulate(std::size_t) {}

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
    std::string text;
    for (Index w : policy_.hidden_widths()) text += (text.empty() ? "" : "-") + std::to_string(w);
    return "fixed MLP " + (text.empty() ? std::string("(linear)") : text);
  }

 private:
  Policy policy_;
};

}  // namespace nasrl::rl
