#pragma once
// GraphHyperNetwork: estimates the weights of any MLP policy obs_dim -> widths... -> act_dim in one
// forward pass (HyperPPO, docs/design.md §4): ArchGraph -> GatedGnn -> node embeddings -> weight
// decoder for the W nodes, bias decoder for the b nodes -> a DynamicMlp<Scalar, Relu>. Node
// features (output widths) enter the GNN encoded by Config.width_encoding against max_tile, so
// the default space maps to (0, 1].
//
// Threading: estimate() and estimate_all() only read the GHN's parameters, so several threads may
// estimate at once with their own EstimateCache. backward() accumulates into the parameter
// gradients and must be called by one thread at a time; it reuses scratch space owned by the GHN.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "nasrl/arch/architecture.hpp"
#include "nasrl/arch/search_space.hpp"
#include "nasrl/core/checkpoint.hpp"
#include "nasrl/core/error.hpp"
#include "nasrl/core/rng.hpp"
#include "nasrl/core/thread_pool.hpp"
#include "nasrl/ghn/arch_graph.hpp"
#include "nasrl/ghn/bias_decoder.hpp"
#include "nasrl/ghn/config.hpp"
#include "nasrl/ghn/estimate_cache.hpp"
#include "nasrl/ghn/gated_gnn.hpp"
#include "nasrl/ghn/layer_blocks.hpp"
#include "nasrl/ghn/weight_decoder.hpp"
#include "nasrl/nn/dynamic_mlp.hpp"

namespace nasrl::ghn {

template <class Scalar = float, GhnConfig Config = GhnConfig{}>
class GraphHyperNetwork {
  static_assert(Config.hidden > 0 && Config.rounds >= 0 && Config.decoder_hidden > 0 &&
                    Config.decoder_features > 0 && Config.max_tile > 0 && Config.bias_hidden > 0,
                "GhnConfig: sizes must be positive and rounds non-negative");

 public:
  using scalar_type = Scalar;
  static constexpr GhnConfig config = Config;
  using Policy = nn::DynamicMlp<Scalar, nn::Relu>;
  using Gnn = GatedGnn<Scalar, Config.hidden, Config.rounds>;
  using Weights = WeightDecoder<Scalar, Config>;
  using Biases = BiasDecoder<Scalar, Config>;
  using Nodes = Matrix<Scalar>;

  using EstimateCache = GhnEstimateCache<Scalar, Config>;

  GraphHyperNetwork(Index obs_dim, Index act_dim, core::Rng& rng)
      : obs_dim_(checked_dim(obs_dim, "obs_dim")),
        act_dim_(checked_dim(act_dim, "act_dim")),
        gnn_(rng),
        weight_decoder_(rng),
        bias_decoder_(rng) {}

  [[nodiscard]] Index obs_dim() const { return obs_dim_; }
  [[nodiscard]] Index act_dim() const { return act_dim_; }

  // A policy of the right shape for `arch` (weights zero until estimate() fills them).
  [[nodiscard]] Policy make_policy(const arch::Architecture& arch) const {
    return Policy(obs_dim_, arch.widths(), act_dim_);
  }

  // Writes the estimated weights of `arch` into policy.weight(i).value / policy.bias(i).value.
  void estimate(const arch::Architecture& arch, EstimateCache& cache, Policy& policy) const {
    forward_features(arch, cache, policy);
    auto features_of = [&](std::size_t) -> const auto& {
      return cache.weights_.features;
    };
    auto target_of = [&](std::size_t, Index l) -> auto& {
      return policy.weight(static_cast<std::size_t>(l)).value;
    };
    weight_decoder_.decode(1, features_of, target_of, 0,
                           Weights::rows_needed(1, features_of, target_of));
    decode_biases(cache, policy);
  }

  // estimate() for several architectures at once (the meta-batch of a HyperPPO minibatch), with
  // the same result: the weight decoder rows that one tile row needs are read from memory once
  // for all of them instead of once per architecture. parallel(n, task) runs task(i) for i < n
  // (serially by default, or on a thread pool: every output is written by one task).
  template <class Parallel = SerialFor>
  void estimate_batch(std::span<const arch::Architecture> archs, std::span<EstimateCache> caches,
                      std::span<Policy> policies, Parallel&& parallel = {}) const {
    core::require(caches.size() == archs.size() && policies.size() == archs.size(),
                  "GraphHyperNetwork::estimate_batch: ", archs.size(), " architectures, ",
                  caches.size(), " caches and ", policies.size(),
                  " policies, expected one of each per architecture");
    parallel(archs.size(),
             [&](std::size_t m) { forward_features(archs[m], caches[m], policies[m]); });
    auto features_of = [&](std::size_t m) -> const auto& {
      return caches[m].weights_.features;
    };
    auto target_of = [&](std::size_t m, Index l) -> auto& {
      return policies[m].weight(static_cast<std::size_t>(l)).value;
    };
    const Index rows = Weights::rows_needed(archs.size(), features_of, target_of);
    constexpr Index rows_per_task = Weights::rows_per_task;
    parallel(static_cast<std::size_t>((rows + rows_per_task - 1) / rows_per_task),
             [&](std::size_t task) {
               const Index begin = static_cast<Index>(task) * rows_per_task;
               weight_decoder_.decode(archs.size(), features_of, target_of, begin,
                                      std::min(rows, begin + rows_per_task));
             });
    parallel(archs.size(), [&](std::size_t m) { decode_biases(caches[m], policies[m]); });
  }

  [[nodiscard]] Policy estimate(const arch::Architecture& arch) const {
    Policy policy = make_policy(arch);
    EstimateCache cache;
    estimate(arch, cache, policy);
    return policy;
  }

  // The reference implementation's way: every decoder output computed, then sliced. Same weights
  // as estimate(); kept for tests and as the benchmark baseline.
  void estimate_full_decode(const arch::Architecture& arch, EstimateCache& cache,
                            Policy& policy) const {
    forward_features(arch, cache, policy);
    for (std::size_t l = 0; l < cache.graph_.num_layers(); ++l) {
      weight_decoder_.decode_full(static_cast<Index>(l), cache.weights_, policy.weight(l).value);
      bias_decoder_.decode_full(static_cast<Index>(l), cache.biases_, policy.bias(l).value);
    }
  }

  // Reads dL/d(estimated weights) from policy.weight(i).grad / policy.bias(i).grad and
  // ACCUMULATES dL/d(GHN parameters). `cache` must hold the estimate that produced `policy`.
  // With `factored`, the gradient of the weight decoder's last Linear (out_weight, out_bias: 97 %
  // of the GHN) is appended there in factored form instead (WeightDecoder::backward_block), to be
  // exchanged between ranks and accumulated with apply_factored_gradients.
  void backward(const EstimateCache& cache, const Policy& policy,
                std::vector<Scalar>* factored = nullptr) {
    backward_batch(std::span<const EstimateCache>(&cache, 1), std::span<const Policy>(&policy, 1),
                   factored);
  }

  // backward() of several estimates at once, bitwise the same as one after the other: the
  // weight decoder's rows and gradient rows that one tile row touches are visited once for all.
  // parallel(n, task) runs the decoder pass's blocks of tile rows (as in estimate_batch; the
  // result does not depend on how).
  template <class Parallel = SerialFor>
  void backward_batch(std::span<const EstimateCache> caches, std::span<const Policy> policies,
                      std::vector<Scalar>* factored = nullptr, Parallel&& parallel = {}) {
    core::require(caches.size() == policies.size(),
                  "GraphHyperNetwork::backward_batch: ", caches.size(), " caches for ",
                  policies.size(), " policies, expected one each");
    Index layers = 0;
    batch_first_.resize(caches.size());
    for (std::size_t m = 0; m < caches.size(); ++m) {
      core::require(caches[m].valid_, "GraphHyperNetwork::backward: the cache holds no estimate");
      detail::require_policy_shape(caches[m].graph_, policies[m], obs_dim_,
                                   "GraphHyperNetwork::backward");
      batch_first_[m] = layers;
      layers += static_cast<Index>(caches[m].graph_.num_layers());
    }
    // Grows only, so that a training loop allocates nothing once the largest batch was seen.
    if (batch_feature_grad_.cols() < layers)
      batch_feature_grad_.resize(Config.decoder_features, layers);
    auto features_of = [&](std::size_t m) -> const auto& {
      return caches[m].weights_.features;
    };
    weight_decoder_.backward_block(
        caches.size(), features_of,
        [&](std::size_t m, Index l) -> const auto& {
          return policies[m].weight(static_cast<std::size_t>(l)).grad;
        },
        [&](std::size_t m) {
          return batch_feature_grad_.middleCols(batch_first_[m],
                                                static_cast<Index>(caches[m].graph_.num_layers()));
        },
        batch_scratch_, factored, parallel);
    for (std::size_t m = 0; m < caches.size(); ++m) {
      const auto n = static_cast<Index>(caches[m].graph_.num_layers());
      backward_rest(caches[m], policies[m], batch_feature_grad_.middleCols(batch_first_[m], n));
    }
  }

  // Accumulates `scale` times the factored decoder gradients of backward(..., factored).
  void apply_factored_gradients(std::span<const Scalar> records, Scalar scale = Scalar(1)) {
    weight_decoder_.apply_factored(records, scale);
  }

  // The parameters whose gradients backward(..., factored) accumulates directly: all but the
  // weight decoder's last Linear.
  template <class F>
  void visit_unfactored_params(F&& f) {
    gnn_.visit_params(f);
    weight_decoder_.hidden_layer.visit_params(f);
    weight_decoder_.feature_layer.visit_params(f);
    bias_decoder_.visit_params(f);
  }

  // Backward of estimate_full_decode (full-width decoder gradient), the benchmark baseline.
  void backward_full_decode(const EstimateCache& cache, const Policy& policy) {
    core::require(cache.valid_, "GraphHyperNetwork::backward: the cache holds no estimate");
    detail::require_policy_shape(cache.graph_, policy, obs_dim_, "GraphHyperNetwork::backward");
    auto& s = scratch_for(cache);
    const auto layers = static_cast<Index>(cache.graph_.num_layers());
    Weights::begin_backward(layers, s.weights);
    for (Index l = 0; l < layers; ++l)
      weight_decoder_.backward_full(l, cache.weights_,
                                    policy.weight(static_cast<std::size_t>(l)).grad, s.weights);
    backward_rest(cache, policy, s.weights.feature_grad);
  }

  // Every architecture of `space`, estimated in parallel over `threads` threads (a pool made for
  // the call; pass one to reuse its threads).
  [[nodiscard]] std::vector<Policy> estimate_all(const arch::SearchSpace& space,
                                                 int threads = 1) const {
    std::vector<Policy> policies;
    policies.reserve(space.size());
    for (const auto& arch : space) policies.push_back(make_policy(arch));
    estimate_all(space, policies, threads);
    return policies;
  }
  void estimate_all(const arch::SearchSpace& space, std::vector<Policy>& policies,
                    int threads) const {
    core::require(threads >= 1, "GraphHyperNetwork::estimate_all: threads = ", threads,
                  ", expected at least 1");
    core::ThreadPool pool(threads);
    estimate_all(space, policies, pool);
  }

  // The same into existing policies (policies[i] shaped for space[i], e.g. from a previous call),
  // which saves constructing thousands of networks.
  //
  // Batched across architectures: first the GNN and the decoder features of every layer (in
  // parallel over architectures, one cache per thread), then, for every block shape (rows, cols
  // within one tile) and every tile column, one GEMM over all layers of that shape, so the
  // decoder's last Linear is read once per shape instead of once per layer. Work is split into
  // fixed tasks dealt round-robin to the threads, so the result does not depend on the thread
  // count; it equals estimate() up to float rounding (GEMM vs matrix-vector summation order).
  void estimate_all(const arch::SearchSpace& space, std::vector<Policy>& policies,
                    core::ThreadPool& pool) const {
    core::require(policies.size() == space.size(),
                  "GraphHyperNetwork::estimate_all: ", policies.size(), " policies for a space of ",
                  space.size(), " architectures, expected one each");
    const detail::BlockGroups groups = detail::group_layers(
        space, obs_dim_, act_dim_, Config.max_tile, [&](std::size_t i, const ArchGraph& graph) {
          detail::require_policy_shape(graph, policies[i], obs_dim_,
                                       "GraphHyperNetwork::estimate_all");
        });
    Matrix<Scalar> features(Config.decoder_features, static_cast<Index>(groups.refs.size()));
    const auto threads = static_cast<std::size_t>(pool.size());
    std::vector<EstimateCache> caches(threads);
    detail::parallel_tasks(pool, space.size(), [&](std::size_t i, std::size_t thread) {
      EstimateCache& cache = caches[thread];
      forward_features(space[i], cache, policies[i]);
      const auto layers = static_cast<Index>(cache.graph_.num_layers());
      for (Index l = 0; l < layers; ++l) {
        const auto lu = static_cast<std::size_t>(l);
        bias_decoder_.decode(l, cache.biases_, policies[i].bias(lu).value);
        features.col(static_cast<Index>(groups.slot[groups.first_slot[i] + lu])) =
            cache.weights_.features.col(l);
      }
    });
    std::vector<Matrix<Scalar>> buffers(threads);
    detail::parallel_tasks(pool, groups.tasks.size(), [&](std::size_t t, std::size_t thread) {
      const auto [g, c] = groups.tasks[t];
      const detail::BlockGroup& group = groups.groups[g];
      auto& buffer = buffers[thread];
      if (buffer.rows() < group.rows || buffer.cols() < group.count)
        buffer.resize(Config.max_tile, std::max(buffer.cols(), group.count));
      auto out = buffer.topLeftCorner(group.rows, group.count);
      weight_decoder_.decode_tile_column(c, group.rows,
                                         features.middleCols(group.first, group.count), out);
      for (Index k = 0; k < group.count; ++k) {
        const detail::LayerRef& ref = groups.refs[static_cast<std::size_t>(group.first + k)];
        auto& weight = policies[ref.policy].weight(ref.layer).value;
        detail::scatter_tile_column(out.col(k), c, Config.max_tile,
                                    Weights::normaliser(weight.cols()), weight);
      }
    });
  }

  template <class F>
  void visit_params(F&& f) {
    visit_all(*this, f);
  }
  template <class F>
  void visit_params(F&& f) const {
    visit_all(*this, f);
  }

  // Parameter values with the dimensions and config they belong to (the trainer saves its
  // optimiser's moments).
  void save(core::CheckpointWriter& writer, const std::string& prefix) const {
    write_checkpoint_header(writer, prefix, Config, obs_dim_, act_dim_, sizeof(Scalar));
    writer.add_params(prefix + "/params", *this);
  }

  void load(const core::CheckpointReader& reader, const std::string& prefix) {
    check_checkpoint_header(reader, prefix, "GraphHyperNetwork::load", Config, obs_dim_, act_dim_,
                            sizeof(Scalar));
    reader.read_params(prefix + "/params", *this);
  }

  Gnn& gnn() { return gnn_; }
  Weights& weight_decoder() { return weight_decoder_; }
  Biases& bias_decoder() { return bias_decoder_; }

 private:
  struct BackwardScratch {
    typename Gnn::GradWorkspace gnn;
    typename Weights::GradWorkspace weights;
    typename Biases::GradWorkspace biases;
    Nodes node_grad;
  };

  template <class Self, class F>
  static void visit_all(Self& self, F& f) {
    self.gnn_.visit_params(f);
    self.weight_decoder_.visit_params(f);
    self.bias_decoder_.visit_params(f);
  }

  static Index checked_dim(Index dim, const char* name) {
    core::require(dim > 0, "GraphHyperNetwork: ", name, " = ", dim, ", expected a positive size");
    return dim;
  }

  // GNN, node embeddings and decoder features of every layer, in cache.
  void forward_features(const arch::Architecture& arch, EstimateCache& cache,
                        const Policy& policy) const {
    cache.valid_ = false;
    cache.graph_.assign(arch, obs_dim_, act_dim_);
    detail::require_policy_shape(cache.graph_, policy, obs_dim_, "GraphHyperNetwork::estimate");
    const auto& nodes =
        gnn_.forward(cache.graph_, Config.max_tile, Config.width_encoding, cache.gnn_);
    const auto layers = static_cast<Index>(cache.graph_.num_layers());
    cache.weight_nodes_.resize(Config.hidden, layers);
    cache.bias_nodes_.resize(Config.hidden, layers);
    for (Index l = 0; l < layers; ++l) {
      const auto lu = static_cast<std::size_t>(l);
      cache.weight_nodes_.col(l) = nodes.col(static_cast<Index>(ArchGraph::weight_node(lu)));
      cache.bias_nodes_.col(l) = nodes.col(static_cast<Index>(ArchGraph::bias_node(lu)));
    }
    weight_decoder_.features(cache.weight_nodes_, cache.weights_);
    bias_decoder_.features(cache.bias_nodes_, cache.biases_);
    cache.valid_ = true;
  }

  void decode_biases(EstimateCache& cache, Policy& policy) const {
    for (Index l = 0; l < static_cast<Index>(cache.graph_.num_layers()); ++l)
      bias_decoder_.decode(l, cache.biases_, policy.bias(static_cast<std::size_t>(l)).value);
  }

  // One scratch per layer count: every size in it depends only on that count, so backward
  // allocates nothing once each depth has been seen.
  BackwardScratch& scratch_for(const EstimateCache& cache) {
    const std::size_t depth_slot = cache.graph_.num_layers();
    if (scratch_.size() <= depth_slot) scratch_.resize(depth_slot + 1);
    return scratch_[depth_slot];
  }

  // Everything of backward() after the weight decoder's last Linear: `feature_grad` holds
  // dL/d(its input features), one column per layer.
  template <class FeatureGrad>
  void backward_rest(const EstimateCache& cache, const Policy& policy,
                     const FeatureGrad& feature_grad) {
    auto& s = scratch_for(cache);
    const auto layers = static_cast<Index>(cache.graph_.num_layers());
    Weights::begin_backward(layers, s.weights);
    if (s.weights.feature_grad.data() != feature_grad.data()) s.weights.feature_grad = feature_grad;
    Biases::begin_backward(layers, s.biases);
    for (Index l = 0; l < layers; ++l)
      bias_decoder_.backward_block(l, cache.biases_, policy.bias(static_cast<std::size_t>(l)).grad,
                                   s.biases);
    weight_decoder_.backward_features(cache.weight_nodes_, cache.weights_, s.weights);
    bias_decoder_.backward_features(cache.bias_nodes_, cache.biases_, s.biases);
    s.node_grad.setZero(Config.hidden, static_cast<Index>(cache.graph_.num_nodes()));
    for (Index l = 0; l < layers; ++l) {
      const auto lu = static_cast<std::size_t>(l);
      s.node_grad.col(static_cast<Index>(ArchGraph::weight_node(lu))) = s.weights.input_grad.col(l);
      s.node_grad.col(static_cast<Index>(ArchGraph::bias_node(lu))) = s.biases.input_grad.col(l);
    }
    gnn_.backward(s.node_grad, cache.gnn_, s.gnn);
  }

  Index obs_dim_;
  Index act_dim_;
  Gnn gnn_;
  Weights weight_decoder_;
  Biases bias_decoder_;
  std::vector<BackwardScratch> scratch_;
  typename Weights::GradWorkspace batch_scratch_;  // backward_batch's weight decoder pass
  Matrix<Scalar> batch_feature_grad_;
  std::vector<Index> batch_first_;  // backward_batch: first feature-gradient column of each
};

}  // namespace nasrl::ghn
