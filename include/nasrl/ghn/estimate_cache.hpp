#pragma once
// GraphHyperNetwork<Scalar, Config>::EstimateCache (graph_hypernetwork.hpp): what one estimate
// leaves for its backward pass.

#include "nasrl/core/types.hpp"
#include "nasrl/ghn/arch_graph.hpp"
#include "nasrl/ghn/bias_decoder.hpp"
#include "nasrl/ghn/config.hpp"
#include "nasrl/ghn/gated_gnn.hpp"
#include "nasrl/ghn/weight_decoder.hpp"

namespace nasrl::ghn {

template <class Scalar, GhnConfig Config>
class GraphHyperNetwork;

// The forward state of one architecture's estimate; reuse it across calls and give each thread
// its own. Its sizes depend only on the depth, so reusing it for architectures of one depth
// allocates nothing after the first call (keep one cache per sampled architecture, or per
// depth, in a training loop).
template <class Scalar, GhnConfig Config>
class GhnEstimateCache {
 public:
  [[nodiscard]] const ArchGraph& graph() const { return graph_; }
  // Inputs of the decoders' last Linear, one column per layer (for inspection and tests).
  [[nodiscard]] const auto& weight_features() const { return weights_.features; }
  [[nodiscard]] const auto& bias_features() const { return biases_.hidden; }

 private:
  template <class, GhnConfig>
  friend class GraphHyperNetwork;
  using Gnn = GatedGnn<Scalar, Config.hidden, Config.rounds>;
  using Weights = WeightDecoder<Scalar, Config>;
  using Biases = BiasDecoder<Scalar, Config>;
  using Nodes = Matrix<Scalar>;
  ArchGraph graph_;
  typename Gnn::Workspace gnn_;
  Nodes weight_nodes_;
  Nodes bias_nodes_;
  typename Weights::Workspace weights_;
  typename Biases::Workspace biases_;
  bool valid_ = false;
};

}  // namespace nasrl::ghn
