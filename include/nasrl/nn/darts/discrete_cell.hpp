#pragma once
// δ(α) for one cell (seed 001 §2, docs/design.md §7): per edge the argmax of softmax(α / τ) over
// the non-Zero ops; per node the top-K incoming edges ranked by that maximum probability. The
// result, a DiscreteCell, is a run-time structure with its own weights — fresh for retraining from
// scratch, or copied from the supernet's cell to compare both forwards.

#include <algorithm>
#include <cstddef>
#include <optional>
#include <sstream>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "nasrl/nn/darts/cell.hpp"

namespace nasrl::nn::darts {

// One kept edge of a node: the source state and the op chosen for it.
struct EdgeChoice {
  Index from = 0;
  std::size_t op = 0;        // index into the op set
  double probability = 0.0;  // softmax weight of that op when chosen
};

// δ(α) for one cell: per intermediate node its kept edges, sources ascending. A node with fewer
// incoming edges than `keep` keeps them all.
template <class S, int I, class Set>
[[nodiscard]] std::vector<std::vector<EdgeChoice>> choose_edges(const Cell<S, I, Set>& cell,
                                                                Index keep) {
  core::require(keep >= 1, "choose_edges: K = ", keep, ", expected at least one edge per node");
  std::vector<std::vector<EdgeChoice>> nodes(I);
  for (Index node = 0; node < I; ++node) {
    auto& choices = nodes[std::size_t(node)];
    for (Index from = 0; from < cell.num_inputs() + node; ++from) {
      const Vector<S> weights = cell.edge(node, from).weights();
      EdgeChoice best{from, Set::size, -1.0};
      for (std::size_t o = 0; o < Set::size; ++o)
        if (o != Set::zero_index && double(weights(Index(o))) > best.probability)
          best = {from, o, double(weights(Index(o)))};
      choices.push_back(best);
    }
    // Stable: among equal probabilities the earlier source wins.
    std::stable_sort(choices.begin(), choices.end(), [](const EdgeChoice& a, const EdgeChoice& b) {
      return a.probability > b.probability;
    });
    if (Index(choices.size()) > keep) choices.resize(std::size_t(keep));
    std::sort(choices.begin(), choices.end(),
              [](const EdgeChoice& a, const EdgeChoice& b) { return a.from < b.from; });
  }
  return nodes;
}

template <class S, class Set>
class DiscreteCell {
 public:
  using scalar_type = S;
  using op_set = Set;
  using OpVariant = typename Set::template Variant<S>;
  static constexpr int in_dim = Dynamic;
  static constexpr int out_dim = Dynamic;

  struct Edge {
    Index from;
    OpVariant op;
  };
  using Projection = nn::Dense<S, Dynamic, Dynamic>;

  // Fresh ops for the chosen edges, initialised from rng.
  DiscreteCell(const CellConfig& config, const std::vector<std::vector<EdgeChoice>>& choices,
               core::Rng& rng)
      : DiscreteCell(config, make_nodes(config, choices)) {
    for (auto& node : nodes_)
      for (auto& edge : node) std::visit([&](auto& op) { op.init(rng); }, edge.op);
    if (config_.output == CellOutput::concat_dense) projection_.init_orthogonal(rng, 1.0);
  }

  // Ops given explicitly (used to copy a supernet's weights).
  DiscreteCell(const CellConfig& config, std::vector<std::vector<Edge>> nodes)
      : config_((config.validate(), config)), nodes_(std::move(nodes)) {
    core::require(!nodes_.empty(), "DiscreteCell: no intermediate nodes, expected at least one");
    for (std::size_t node = 0; node < nodes_.size(); ++node) {
      core::require(!nodes_[node].empty(), "DiscreteCell: node ", node,
                    " has no incoming edge, expected at least one");
      for (const auto& edge : nodes_[node]) {
        core::require(edge.from >= 0 && edge.from < config_.num_inputs + Index(node),
                      "DiscreteCell: node ", node, " reads state ", edge.from, ", expected 0..",
                      config_.num_inputs + Index(node) - 1);
        const Index op_width =
            std::visit([](const auto& op) { return Index(op.width()); }, edge.op);
        core::require(op_width == config_.width, "DiscreteCell: an op of node ", node,
                      " has width ", op_width, ", expected the cell width ", config_.width);
      }
    }
    if (config_.output == CellOutput::concat_dense)
      projection_ = Projection(num_nodes() * config_.width, config_.width);
    states_.resize(std::size_t(config_.num_inputs) + nodes_.size());
    state_grads_.resize(states_.size());
  }

  [[nodiscard]] const CellConfig& config() const { return config_; }
  [[nodiscard]] Index num_nodes() const { return Index(nodes_.size()); }
  [[nodiscard]] Index num_inputs() const { return config_.num_inputs; }
  [[nodiscard]] Index input_size() const { return config_.width; }
  [[nodiscard]] Index output_size() const { return config_.width; }
  [[nodiscard]] const std::vector<std::vector<Edge>>& nodes() const { return nodes_; }
  [[nodiscard]] Projection& projection() { return projection_; }
  [[nodiscard]] const Projection& projection() const { return projection_; }

  template <class Derived>
  const Batch<S>& forward(const Eigen::MatrixBase<Derived>& x) {
    take_input(config_, states_, x, "DiscreteCell");
    return run_forward(x.cols());
  }
  template <class D0, class D1>
  const Batch<S>& forward(const Eigen::MatrixBase<D0>& x0, const Eigen::MatrixBase<D1>& x1) {
    take_inputs(config_, states_, x0, x1, "DiscreteCell");
    return run_forward(x0.cols());
  }

  template <class Derived>
  const Batch<S>& backward(const Eigen::MatrixBase<Derived>& dy) {
    const Index batch = output_.cols();
    require_output_gradient(config_, dy, batch, "DiscreteCell");
    const Index inputs = config_.num_inputs;
    const Index count = num_nodes();
    for (auto& grad : state_grads_) grad.setZero(config_.width, batch);
    switch (config_.output) {
      case CellOutput::concat_dense: {
        const auto& dconcat = projection_.backward(dy);
        for (Index j = 0; j < count; ++j)
          state_grads_[std::size_t(inputs + j)] =
              dconcat.middleRows(j * config_.width, config_.width);
        break;
      }
      case CellOutput::last_node:
        state_grads_.back() = dy;
        break;
      case CellOutput::sum:
        for (Index j = 0; j < count; ++j) state_grads_[std::size_t(inputs + j)] = dy;
        break;
    }
    for (Index node = count - 1; node >= 0; --node) {
      const auto& node_grad = state_grads_[std::size_t(inputs + node)];
      for (auto& edge : nodes_[std::size_t(node)])
        state_grads_[std::size_t(edge.from)] += std::visit(
            [&](auto& op) -> const Batch<S>& { return op.backward(node_grad); }, edge.op);
    }
    return state_grads_[0];
  }

  [[nodiscard]] const Batch<S>& input_gradient(Index input) const {
    core::require(input >= 0 && input < config_.num_inputs, "DiscreteCell::input_gradient: input ",
                  input, ", expected 0..", config_.num_inputs - 1);
    return state_grads_[std::size_t(input)];
  }
  [[nodiscard]] const Batch<S>& output() const { return output_; }

  template <class F>
  void visit_params(F&& f) {
    for (auto& node : nodes_)
      for (auto& edge : node) std::visit([&](auto& op) { op.visit_params(f); }, edge.op);
    if (config_.output == CellOutput::concat_dense) projection_.visit_params(f);
  }

  [[nodiscard]] std::string state_name(Index state) const {
    std::ostringstream name;
    if (state < config_.num_inputs)
      name << "in" << state;
    else
      name << "node" << state - config_.num_inputs;
    return name.str();
  }
  [[nodiscard]] static std::string_view op_name(const OpVariant& op) {
    return Set::names[op.index()];
  }

  // "node1 <- in0 (dense_relu), node0 (skip)" per node, then the output rule.
  [[nodiscard]] std::string to_string() const {
    std::ostringstream text;
    text << "cell: width " << config_.width << ", " << config_.num_inputs << " input(s), "
         << num_nodes() << " node(s)\n";
    for (Index node = 0; node < num_nodes(); ++node) {
      text << "  " << state_name(config_.num_inputs + node) << " <-";
      const auto& edges = nodes_[std::size_t(node)];
      for (std::size_t e = 0; e < edges.size(); ++e)
        text << (e == 0 ? " " : ", ") << state_name(edges[e].from) << " (" << op_name(edges[e].op)
             << ")";
      text << "\n";
    }
    text << "  out = " << darts::to_string(config_.output) << "\n";
    return text.str();
  }

  // The cell as a Graphviz digraph.
  [[nodiscard]] std::string to_dot(const std::string& graph_name = "cell") const {
    std::ostringstream dot;
    dot << "digraph " << graph_name << " {\n  rankdir=LR;\n";
    write_dot_body(dot, "", "  ");
    dot << "}\n";
    return dot.str();
  }

  // Statements of the graph, node ids prefixed so that several cells share one graph.
  void write_dot_body(std::ostream& dot, const std::string& prefix,
                      const std::string& indent) const {
    for (Index s = 0; s < config_.num_inputs; ++s)
      dot << indent << prefix << state_name(s) << " [shape=box, label=\"" << state_name(s)
          << "\"];\n";
    for (Index node = 0; node < num_nodes(); ++node) {
      const std::string name = state_name(config_.num_inputs + node);
      dot << indent << prefix << name << " [shape=ellipse, label=\"" << name << "\"];\n";
      for (const auto& edge : nodes_[std::size_t(node)])
        dot << indent << prefix << state_name(edge.from) << " -> " << prefix << name << " [label=\""
            << op_name(edge.op) << "\"];\n";
    }
    dot << indent << prefix << "out [shape=box, label=\"out (" << darts::to_string(config_.output)
        << ")\"];\n";
    for (Index node = 0; node < num_nodes(); ++node)
      if (config_.output != CellOutput::last_node || node + 1 == num_nodes())
        dot << indent << prefix << state_name(config_.num_inputs + node) << " -> " << prefix
            << "out;\n";
  }

 private:
  template <std::size_t... J>
  static OpVariant make_op(std::size_t op, Index width, std::index_sequence<J...>) {
    std::optional<OpVariant> result;
    static_cast<void>(
        ((op == J ? (result.emplace(std::in_place_index<J>, width), true) : false) || ...));
    core::require(result.has_value(), "DiscreteCell: op index ", op, ", expected 0..",
                  Set::size - 1);
    return std::move(*result);
  }

  static std::vector<std::vector<Edge>> make_nodes(
      const CellConfig& config, const std::vector<std::vector<EdgeChoice>>& choices) {
    std::vector<std::vector<Edge>> nodes(choices.size());
    for (std::size_t node = 0; node < choices.size(); ++node)
      for (const auto& choice : choices[node]) {
        core::require(choice.op != Set::zero_index, "DiscreteCell: node ", node,
                      " would keep a ZeroOp from state ", choice.from, ", expected another op");
        nodes[node].push_back(
            {choice.from, make_op(choice.op, config.width, std::make_index_sequence<Set::size>{})});
      }
    return nodes;
  }

  const Batch<S>& run_forward(Index batch) {
    const Index inputs = config_.num_inputs;
    const Index count = num_nodes();
    for (Index node = 0; node < count; ++node) {
      auto& state = states_[std::size_t(inputs + node)];
      state.setZero(config_.width, batch);
      for (auto& edge : nodes_[std::size_t(node)]) {
        const auto& source = states_[std::size_t(edge.from)];
        state +=
            std::visit([&](auto& op) -> const Batch<S>& { return op.forward(source); }, edge.op);
      }
    }
    switch (config_.output) {
      case CellOutput::concat_dense:
        concat_.resize(count * config_.width, batch);
        for (Index j = 0; j < count; ++j)
          concat_.middleRows(j * config_.width, config_.width) = states_[std::size_t(inputs + j)];
        output_ = projection_.forward(concat_);
        break;
      case CellOutput::last_node:
        output_ = states_.back();
        break;
      case CellOutput::sum:
        output_ = states_[std::size_t(inputs)];
        for (Index j = 1; j < count; ++j) output_ += states_[std::size_t(inputs + j)];
        break;
    }
    return output_;
  }

  CellConfig config_;
  std::vector<std::vector<Edge>> nodes_;
  Projection projection_{1, 1};
  std::vector<Batch<S>> states_;
  std::vector<Batch<S>> state_grads_;
  Batch<S> concat_;
  Batch<S> output_;
};

// δ(α) of a cell with fresh weights drawn from rng (for retraining from scratch).
template <class S, int I, class Set>
[[nodiscard]] DiscreteCell<S, Set> discretize(const Cell<S, I, Set>& cell, Index keep,
                                              core::Rng& rng) {
  return DiscreteCell<S, Set>(cell.config(), choose_edges(cell, keep), rng);
}

// δ(α) of a cell keeping the supernet's weights of the chosen ops and of the output projection.
template <class S, int I, class Set>
[[nodiscard]] DiscreteCell<S, Set> discretize_with_weights(const Cell<S, I, Set>& cell,
                                                           Index keep) {
  using Result = DiscreteCell<S, Set>;
  const auto choices = choose_edges(cell, keep);
  std::vector<std::vector<typename Result::Edge>> nodes(choices.size());
  for (std::size_t node = 0; node < choices.size(); ++node)
    for (const auto& choice : choices[node]) {
      const auto& mixed = cell.edge(Index(node), choice.from);
      std::optional<typename Result::OpVariant> op;
      [&]<std::size_t... J>(std::index_sequence<J...>) {
        static_cast<void>(
            ((choice.op == J ? (op.emplace(std::in_place_index<J>, std::get<J>(mixed.ops())), true)
                             : false) ||
             ...));
      }
      (std::make_index_sequence<Set::size>{});
      nodes[node].push_back({choice.from, std::move(*op)});
    }
  Result result(cell.config(), std::move(nodes));
  if (cell.config().output == CellOutput::concat_dense) result.projection() = cell.projection();
  return result;
}

}  // namespace nasrl::nn::darts
