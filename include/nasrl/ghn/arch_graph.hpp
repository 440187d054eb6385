#pragma once
// ArchGraph: the computational graph of an MLP policy as the GHN sees it. Nodes, in topological
// order: [input, W1, b1, W2, b2, ..., Wout, bout]; edges form the chain node i -> node i + 1, so
// node v's only predecessor is v - 1 and its only successor v + 1. The features of a node are
// its tensor's shape, as GHN-2 encodes shapes: the output width (0 for the input node) and, for a
// weight node, the input width (0 for the other nodes), so that an output layer knows how many
// neurons feed it.

#include <cstddef>
#include <vector>

#include "nasrl/arch/architecture.hpp"
#include "nasrl/core/error.hpp"

namespace nasrl::ghn {

enum class NodeKind { input, weight, bias };

struct LayerShape {
  Index inputs = 0;   // fan_in
  Index outputs = 0;  // fan_out
  friend bool operator==(const LayerShape&, const LayerShape&) = default;
};

class ArchGraph {
 public:
  ArchGraph() = default;
  ArchGraph(const arch::Architecture& arch, Index obs_dim, Index act_dim) {
    assign(arch, obs_dim, act_dim);
  }

  // Rebuilds the graph in place (keeps its storage, so a reused graph does not allocate).
  void assign(const arch::Architecture& arch, Index obs_dim, Index act_dim) {
    core::require(obs_dim > 0 && act_dim > 0, "ArchGraph: obs_dim ", obs_dim, " and act_dim ",
                  act_dim, ", expected both positive");
    layers_.clear();
    Index fan_in = obs_dim;
    for (Index width : arch.widths()) {
      layers_.push_back({fan_in, width});
      fan_in = width;
    }
    layers_.push_back({fan_in, act_dim});
  }

  [[nodiscard]] std::size_t num_layers() const { return layers_.size(); }
  [[nodiscard]] std::size_t num_nodes() const { return 1 + 2 * layers_.size(); }
  [[nodiscard]] const LayerShape& layer(std::size_t l) const { return layers_[l]; }
  [[nodiscard]] const std::vector<LayerShape>& layers() const { return layers_; }

  [[nodiscard]] static std::size_t weight_node(std::size_t layer) { return 1 + 2 * layer; }
  [[nodiscard]] static std::size_t bias_node(std::size_t layer) { return 2 + 2 * layer; }

  [[nodiscard]] NodeKind kind(std::size_t node) const {
    check_node(node);
    if (node == 0) return NodeKind::input;
    return node % 2 == 1 ? NodeKind::weight : NodeKind::bias;
  }
  [[nodiscard]] std::size_t layer_of(std::size_t node) const {
    core::require(node > 0, "ArchGraph::layer_of: node 0 is the input node, it has no layer");
    check_node(node);
    return (node - 1) / 2;
  }
  [[nodiscard]] Index feature(std::size_t node) const {
    return node == 0 ? 0 : layers_[layer_of(node)].outputs;
  }
  [[nodiscard]] Index fan_in_feature(std::size_t node) const {
    return kind(node) == NodeKind::weight ? layers_[layer_of(node)].inputs : 0;
  }

 private:
  void check_node(std::size_t node) const {
    core::require(node < num_nodes(), "ArchGraph: node ", node, " out of range, the graph has ",
                  num_nodes(), " nodes");
  }

  std::vector<LayerShape> layers_;
};

}  // namespace nasrl::ghn
