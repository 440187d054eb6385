#pragma once
// HyperPPO (seed 000, Algorithm 1): PPO whose policies are estimated by a graph hypernetwork.
// GhnActor samples M architectures per iteration (biased by default), has the GHN estimate their
// weights, re-estimates them before every minibatch loss, and sends the policies' weight
// gradients back through the GHN. The critic sees the architecture as its hidden widths encoded
// as the GHN encodes them (Config.width_encoding, against the space's max width) and zero-padded
// to MaxDepth.

#include <string>
#include <vector>

#include "nasrl/arch/sampler.hpp"
#include "nasrl/arch/search_space.hpp"
#include "nasrl/core/communicator.hpp"
#include "nasrl/core/error.hpp"
#include "nasrl/core/thread_pool.hpp"
#include "nasrl/ghn/graph_hypernetwork.hpp"
#include "nasrl/rl/trainer.hpp"

namespace nasrl::rl {

template <class Scalar, int MaxDepth = 4, ghn::GhnConfig Config = ghn::GhnConfig{}>
class GhnActor {
 public:
  using Ghn = ghn::GraphHyperNetwork<Scalar, Config>;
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

  void begin_iteration(core::Rng& rng, core::ThreadPool& pool) {
    ids_ = sampler_.sample(rng, caches_.size());
    policies_.clear();
    archs_.clear();
    for (std::size_t id : ids_) {
      archs_.push_back(space_->at(id));
      policies_.push_back(ghn_.make_policy(archs_.back()));
    }
    estimate(pool);
  }

  Policy& policy(std::size_t m) { return policies_[m]; }
  [[nodiscard]] std::size_t architecture_id(std::size_t m) const { return ids_[m]; }
  [[nodiscard]] const std::vector<std::size_t>& sampled() const { return ids_; }

  template <class Out>
  void critic_features(std::size_t m, Out&& out) const {
    const auto& widths = space_->at(ids_[m]).widths();
    const auto max_width = static_cast<double>(space_->max_width());
    for (int d = 0; d < MaxDepth; ++d)
      out[d] = d < static_cast<int>(widths.size())
                   ? static_cast<Scalar>(
                         ghn::encode_width(static_cast<double>(widths[static_cast<std::size_t>(d)]),
                                           max_width, Config.width_encoding))
                   : Scalar(0);
  }

  // The GHN parameters changed since the last estimate (an Adam step): estimate all sampled
  // architectures again.
  void refresh(core::ThreadPool& pool) {
    for (auto& policy : policies_) core::zero_grad(policy);
    estimate(pool);
  }
  // After the policies' backward: their gradients into the GHN's, in one batch, the decoder
  // pass's blocks on the pool with `beside` (the trainer's critic) as one more task.
  template <class Beside>
  void accumulate(core::ThreadPool& pool, Beside&& beside) {
    bool beside_done = false;
    auto parallel = [&](std::size_t n, auto&& task) {
      const std::size_t extra = beside_done ? 0 : 1;
      pool.parallel_for(n + extra, [&](std::size_t i) {
        if (i < extra)
          beside();
        else
          task(i - extra);
      });
      beside_done = true;
    };
    ghn_.backward_batch(caches_, policies_, factor_gradients_ ? &factored_ : nullptr, parallel);
    if (!beside_done) beside();
  }

  // Data-parallel training: instead of all-reducing the weight decoder's 128 x 65 536 gradient,
  // every rank records its architectures' gradients factored (feature column and tile gradient
  // per layer: ~Σ out·in values), the records of all ranks are gathered and every rank
  // accumulates them in rank order, so all hold the same mean gradient; the remaining
  // parameters (visit_allreduced_params) go through the usual all-reduce.
  void factor_gradients(bool on) {
    factor_gradients_ = on;
    factored_.clear();
  }
  void exchange_factored_gradients(core::Communicator& comm) {
    comm.allgatherv(factored_, gathered_, gathered_counts_);
    ghn_.apply_factored_gradients(gathered_, Scalar(1) / static_cast<Scalar>(comm.size()));
    factored_.clear();
  }
  [[nodiscard]] bool factors_gradients() const { return factor_gradients_; }
  // Values every rank received in the last exchange.
  [[nodiscard]] std::size_t values_gathered() const { return gathered_.size(); }
  template <class F>
  void visit_allreduced_params(F&& f) {
    if (factor_gradients_)
      ghn_.visit_unfactored_params(f);
    else
      ghn_.visit_params(f);
  }

  template <class F>
  void visit_params(F&& f) {
    ghn_.visit_params(f);
  }
  void save(core::CheckpointWriter& writer, const std::string& prefix) {
    ghn_.save(writer, prefix + "/ghn");
    sampler_.save(writer, prefix + "/sampler");
  }
  void load(const core::CheckpointReader& reader, const std::string& prefix) {
    ghn_.load(reader, prefix + "/ghn");
    sampler_.load(reader, prefix + "/sampler");
  }

  Ghn& ghn() { return ghn_; }
  const Ghn& ghn() const { return ghn_; }
  [[nodiscard]] const arch::SearchSpace& space() const { return *space_; }

 private:
  // The sampled architectures' weights in one batch (the decoder is read once for all), on the
  // pool.
  void estimate(core::ThreadPool& pool) {
    ghn_.estimate_batch(archs_, caches_, policies_,
                        [&](std::size_t n, auto&& task) { pool.parallel_for(n, task); });
  }

  const arch::SearchSpace* space_;
  Ghn ghn_;
  arch::Sampler sampler_;
  std::vector<Cache> caches_;
  std::vector<Policy> policies_;
  std::vector<arch::Architecture> archs_;
  std::vector<std::size_t> ids_;
  bool factor_gradients_ = false;
  std::vector<Scalar> factored_;
  std::vector<Scalar> gathered_;
  std::vector<int> gathered_counts_;
};

// The search space must outlive the trainer. Config sizes the GHN (the HyperPPO reference's by
// default); a max_tile at the space's largest width avoids tiling with a far smaller decoder.
template <env::Env E, int MaxDepth = 4, class Scalar = float,
          ghn::GhnConfig Config = ghn::GhnConfig{}>
class HyperPpo : public Trainer<E, GhnActor<Scalar, MaxDepth, Config>, Scalar> {
  using Actor = GhnActor<Scalar, MaxDepth, Config>;
  using Base = Trainer<E, Actor, Scalar>;

 public:
  HyperPpo(const PpoConfig& config, const arch::SearchSpace& space, env::VecEnv<E>& envs,
           core::Rng rng)
      : Base(config, make_actor(config, space, rng), envs, rng.split(1), space.size()) {}

  typename Actor::Ghn& ghn() { return this->actor().ghn(); }
  const typename Actor::Ghn& ghn() const { return this->actor().ghn(); }
  [[nodiscard]] const arch::SearchSpace& space() const { return this->actor().space(); }

 private:
  static Actor make_actor(const PpoConfig& config, const arch::SearchSpace& space, core::Rng& rng) {
    return Actor(space, E::obs_dim, E::act_dim, static_cast<std::size_t>(config.meta_batch),
                 config.sampler, rng);
  }
};

}  // namespace nasrl::rl
