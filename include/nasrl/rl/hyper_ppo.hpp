#pragma once
// HyperPPO (seed 000, Algorithm 1): PPO whose policies are estimated by a graph hypernetwork.
// GhnActor samples M architectures per iteration (biased by default), has the GHN estimate their
// weights, re-estimates them before every minibatch loss, and sends the policies' weight
// gradients back through the GHN. The critic sees the architecture as its hidden widths scaled
// by the space's max width and zero-padded to MaxDepth.

#include <string>
#include <vector>

#include "nasrl/arch/sampler.hpp"
#include "nasrl/arch/search_space.hpp"
#include "nasrl/core/error.hpp"
#include "nasrl/ghn/graph_hypernetwork.hpp"
#include "nasrl/rl/trainer.hpp"

namespace nasrl::rl {

template <class Scalar, int MaxDepth = 4>
class GhnActor {
 public:
  using Ghn = ghn::GraphHyperNetwork<Scalar>;
  using Policy = nn::DynamicMlp<Scalar, nn::Relu>;
  using Cache = typename Ghn::EstimateCache;
  static constexpr bool per_architecture_std = true;  // may use VSD
  static constexpr int critic_feature_dim = MaxDepth;

  GhnActor(const arch::SearchSpace& space, Index obs_dim, Index act_dim, std::size_t meta_batch,
           arch::SamplingMode sampling, core::Rng& rng)
      : space_(&space),
        ghn_(obs_dim, act_dim, rng),
        sampler_(sampling, space),
        caches_(meta_batch) {
    core::require(space.max_depth() <= MaxDepth, "HyperPpo: the search space is ",
                  space.max_depth(), " layers deep, the critic's architecture encoding holds ",
                  MaxDepth, " (raise HyperPpo's MaxDepth)");
    core::require(meta_batch >= 1 && meta_batch <= space.size(), "HyperPpo: meta_batch ",
                  meta_batch, ", expected 1..", space.size(), " (the search space size)");
    policies_.reserve(meta_batch);
    ids_.resize(meta_batch);
  }

  [[nodiscard]] std::size_t groups() const { return caches_.size(); }

  void begin_iteration(core::Rng& rng) {
    ids_ = sampler_.sample(rng, caches_.size());
    policies_.clear();
    for (std::size_t m = 0; m < ids_.size(); ++m) {
      policies_.push_back(ghn_.make_policy(space_->at(ids_[m])));
      ghn_.estimate(space_->at(ids_[m]), caches_[m], policies_[m]);
    }
  }

  Policy& policy(std::size_t m) { return policies_[m]; }
  [[nodiscard]] std::size_t architecture_id(std::size_t m) const { return ids_[m]; }
  [[nodiscard]] const std::vector<std::size_t>& sampled() const { return ids_; }

  template <class Out>
  void critic_features(std::size_t m, Out&& out) const {
    const auto& widths = space_->at(ids_[m]).widths();
    const double scale = 1.0 / static_cast<double>(space_->max_width());
    for (int d = 0; d < MaxDepth; ++d)
      out[d] = d < static_cast<int>(widths.size())
                   ? static_cast<Scalar>(static_cast<double>(widths[static_cast<std::size_t>(d)]) *
                                         scale)
                   : Scalar(0);
  }

  // The GHN parameters changed since the last estimate (an Adam step): estimate again.
  void refresh(std::size_t m) {
    core::zero_grad(policies_[m]);
    ghn_.estimate(space_->at(ids_[m]), caches_[m], policies_[m]);
  }
  void accumulate(std::size_t m) { ghn_.backward(caches_[m], policies_[m]); }

  template <class F>
  void visit_params(F&& f) {
    ghn_.visit_params(f);
  }
  void save(core::CheckpointWriter& writer, const std::string& prefix) {
    ghn_.save(writer, prefix + "/ghn");
  }
  void load(const core::CheckpointReader& reader, const std::string& prefix) {
    ghn_.load(reader, prefix + "/ghn");
  }

  Ghn& ghn() { return ghn_; }
  const Ghn& ghn() const { return ghn_; }
  [[nodiscard]] const arch::SearchSpace& space() const { return *space_; }

 private:
  const arch::SearchSpace* space_;
  Ghn ghn_;
  arch::Sampler sampler_;
  std::vector<Cache> caches_;
  std::vector<Policy> policies_;
  std::vector<std::size_t> ids_;
};

// The search space must outlive the trainer.
template <env::Env E, int MaxDepth = 4, class Scalar = float>
class HyperPpo : public Trainer<E, GhnActor<Scalar, MaxDepth>, Scalar> {
  using Base = Trainer<E, GhnActor<Scalar, MaxDepth>, Scalar>;

 public:
  HyperPpo(const PpoConfig& config, const arch::SearchSpace& space, env::VecEnv<E>& envs,
           core::Rng rng)
      : Base(config, make_actor(config, space, rng), envs, rng.split(1), space.size()) {}

  typename GhnActor<Scalar, MaxDepth>::Ghn& ghn() { return this->actor().ghn(); }
  const typename GhnActor<Scalar, MaxDepth>::Ghn& ghn() const { return this->actor().ghn(); }
  [[nodiscard]] const arch::SearchSpace& space() const { return this->actor().space(); }

 private:
  static GhnActor<Scalar, MaxDepth> make_actor(const PpoConfig& config,
                                               const arch::SearchSpace& space, core::Rng& rng) {
    return GhnActor<Scalar, MaxDepth>(space, E::obs_dim, E::act_dim,
                                      static_cast<std::size_t>(config.meta_batch), config.sampler,
                                      rng);
  }
};

}  // namespace nasrl::rl
