#pragma once
// Cell: a DARTS cell over feature vectors (docs/design.md §7). States 0..num_inputs-1 are the
// cell's inputs (1 or 2); intermediate node j (state num_inputs + j) is Σ_{i < num_inputs + j}
// MixedOp_ij(state_i). The output is the concat of the I intermediate nodes through a Dense
// (I·D -> D, the paper's "Conv1x1"), the last node, or the sum of the nodes.

#include <array>
#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include "nasrl/nn/darts/mixed_op.hpp"

namespace nasrl::nn::darts {

enum class CellOutput { concat_dense, last_node, sum };

[[nodiscard]] inline std::string_view to_string(CellOutput output) {
  switch (output) {
    case CellOutput::concat_dense:
      return "concat_dense";
    case CellOutput::last_node:
      return "last_node";
    case CellOutput::sum:
      return "sum";
  }
  return "unknown";
}

struct CellConfig {
  Index width = 16;  // D: every state of the cell has D features
  Index num_inputs = 1;
  CellOutput output = CellOutput::concat_dense;
  double temperature = 1.0;  // τ of every MixedOp

  void validate() const {
    core::require(width > 0, "CellConfig: width ", width, ", expected a positive width");
    core::require(num_inputs == 1 || num_inputs == 2, "CellConfig: num_inputs ", num_inputs,
                  ", expected 1 or 2");
  }
};

// The shared input handling of Cell and DiscreteCell (`cell` names the type in the errors):
// forward(x) or forward(x0, x1) checked against the config and copied into the first states.
template <class States, class Derived>
void take_input(const CellConfig& config, States& states, const Eigen::MatrixBase<Derived>& x,
                std::string_view cell) {
  const std::string where = std::string(cell) + "::forward";
  core::require(config.num_inputs == 1, where, ": the cell has ", config.num_inputs,
                " inputs, expected forward(x0, x1)");
  require_rows(x, config.width, where.c_str());
  states[0] = x;
}
template <class States, class D0, class D1>
void take_inputs(const CellConfig& config, States& states, const Eigen::MatrixBase<D0>& x0,
                 const Eigen::MatrixBase<D1>& x1, std::string_view cell) {
  const std::string where = std::string(cell) + "::forward";
  core::require(config.num_inputs == 2, where, ": the cell has ", config.num_inputs,
                " input, expected forward(x)");
  require_rows(x0, config.width, (where + " (input 0)").c_str());
  require_rows(x1, config.width, (where + " (input 1)").c_str());
  core::require(x0.cols() == x1.cols(), where, ": inputs have ", x0.cols(), " and ", x1.cols(),
                " columns, expected the same batch");
  states[0] = x0;
  states[1] = x1;
}
// backward(dy): dy must have the shape of the last forward output.
template <class Derived>
void require_output_gradient(const CellConfig& config, const Eigen::MatrixBase<Derived>& dy,
                             Index batch, std::string_view cell) {
  core::require(dy.rows() == config.width && dy.cols() == batch, cell, "::backward: gradient is ",
                dy.rows(), "x", dy.cols(), ", expected ", config.width, "x", batch,
                " (the shape of the last forward output)");
}

// Index of edge (from -> node) in a cell's edge list, nodes in order, sources ascending.
[[nodiscard]] constexpr Index edge_index(Index num_inputs, Index node, Index from) {
  return node * num_inputs + node * (node - 1) / 2 + from;
}

template <class S, int I, class Set = DefaultOpSet>
class Cell {
  static_assert(I >= 1, "Cell: needs at least one intermediate node");

 public:
  using scalar_type = S;
  using op_set = Set;
  using Edge = MixedOp<S, Set>;
  static constexpr int in_dim = Dynamic;
  static constexpr int out_dim = Dynamic;
  static constexpr int num_nodes = I;

  explicit Cell(const CellConfig& config) : config_((config.validate(), config)) {
    for (Index node = 0; node < I; ++node)
      for (Index from = 0; from < config.num_inputs + node; ++from)
        edges_.emplace_back(config.width, config.temperature);
    if (config.output == CellOutput::concat_dense)
      projection_ = Projection(I * config.width, config.width);
  }

  void init(core::Rng& rng) {
    for (auto& edge : edges_) edge.init(rng);
    if (config_.output == CellOutput::concat_dense) projection_.init_orthogonal(rng, 1.0);
  }

  [[nodiscard]] const CellConfig& config() const { return config_; }
  [[nodiscard]] Index width() const { return config_.width; }
  [[nodiscard]] Index num_inputs() const { return config_.num_inputs; }
  [[nodiscard]] Index input_size() const { return config_.width; }
  [[nodiscard]] Index output_size() const { return config_.width; }
  [[nodiscard]] Index num_edges() const { return Index(edges_.size()); }

  void set_temperature(double temperature) {
    for (auto& edge : edges_) edge.set_temperature(temperature);
    config_.temperature = temperature;
  }

  // The edge from state `from` (0..num_inputs-1 are inputs, then nodes) into node `node`.
  [[nodiscard]] Edge& edge(Index node, Index from) { return edges_[checked_edge(node, from)]; }
  [[nodiscard]] const Edge& edge(Index node, Index from) const {
    return edges_[checked_edge(node, from)];
  }

  // One-input form (num_inputs == 1).
  template <class Derived>
  const Batch<S>& forward(const Eigen::MatrixBase<Derived>& x) {
    take_input(config_, states_, x, "Cell");
    return run_forward(x.cols());
  }
  // Two-input form (num_inputs == 2).
  template <class D0, class D1>
  const Batch<S>& forward(const Eigen::MatrixBase<D0>& x0, const Eigen::MatrixBase<D1>& x1) {
    take_inputs(config_, states_, x0, x1, "Cell");
    return run_forward(x0.cols());
  }

  // Returns dL/d(input 0); input_gradient(1) holds dL/d(input 1) of a two-input cell.
  template <class Derived>
  const Batch<S>& backward(const Eigen::MatrixBase<Derived>& dy) {
    const Index batch = output_.cols();
    require_output_gradient(config_, dy, batch, "Cell");
    const Index inputs = config_.num_inputs;
    for (Index s = 0; s < inputs + I; ++s) state_grads_[s].setZero(config_.width, batch);
    switch (config_.output) {
      case CellOutput::concat_dense: {
        const auto& dconcat = projection_.backward(dy);
        for (Index j = 0; j < I; ++j)
          state_grads_[inputs + j] = dconcat.middleRows(j * config_.width, config_.width);
        break;
      }
      case CellOutput::last_node:
        state_grads_[inputs + I - 1] = dy;
        break;
      case CellOutput::sum:
        for (Index j = 0; j < I; ++j) state_grads_[inputs + j] = dy;
        break;
    }
    // A node's gradient is complete once every later node has been propagated.
    for (Index node = I - 1; node >= 0; --node)
      for (Index from = 0; from < inputs + node; ++from)
        state_grads_[from] +=
            edges_[edge_index(inputs, node, from)].backward(state_grads_[inputs + node]);
    return state_grads_[0];
  }

  [[nodiscard]] const Batch<S>& input_gradient(Index input) const {
    core::require(input >= 0 && input < config_.num_inputs, "Cell::input_gradient: input ", input,
                  ", expected 0..", config_.num_inputs - 1);
    return state_grads_[input];
  }
  [[nodiscard]] const Batch<S>& output() const { return output_; }

  template <class F>
  void visit_weight_params(F&& f) {
    for (auto& edge : edges_) edge.visit_weight_params(f);
    if (config_.output == CellOutput::concat_dense) projection_.visit_params(f);
  }
  template <class F>
  void visit_arch_params(F&& f) {
    for (auto& edge : edges_) edge.visit_arch_params(f);
  }
  template <class F>
  void visit_params(F&& f) {
    visit_weight_params(f);
    visit_arch_params(f);
  }

  using Projection = nn::Dense<S, Dynamic, Dynamic>;
  [[nodiscard]] Projection& projection() { return projection_; }
  [[nodiscard]] const Projection& projection() const { return projection_; }

 private:
  [[nodiscard]] std::size_t checked_edge(Index node, Index from) const {
    core::require(node >= 0 && node < I, "Cell::edge: node ", node, ", expected 0..", I - 1);
    core::require(from >= 0 && from < config_.num_inputs + node, "Cell::edge: source ", from,
                  " of node ", node, ", expected 0..", config_.num_inputs + node - 1);
    return std::size_t(edge_index(config_.num_inputs, node, from));
  }

  const Batch<S>& run_forward(Index batch) {
    const Index inputs = config_.num_inputs;
    for (Index node = 0; node < I; ++node) {
      auto& state = states_[inputs + node];
      state.setZero(config_.width, batch);
      for (Index from = 0; from < inputs + node; ++from)
        state += edges_[edge_index(inputs, node, from)].forward(states_[from]);
    }
    switch (config_.output) {
      case CellOutput::concat_dense:
        concat_.resize(I * config_.width, batch);
        for (Index j = 0; j < I; ++j)
          concat_.middleRows(j * config_.width, config_.width) = states_[inputs + j];
        output_ = projection_.forward(concat_);
        break;
      case CellOutput::last_node:
        output_ = states_[inputs + I - 1];
        break;
      case CellOutput::sum:
        output_ = states_[inputs];
        for (Index j = 1; j < I; ++j) output_ += states_[inputs + j];
        break;
    }
    return output_;
  }

  CellConfig config_;
  std::vector<Edge> edges_;
  Projection projection_{1, 1};
  std::array<Batch<S>, I + 2> states_;
  std::array<Batch<S>, I + 2> state_grads_;
  Batch<S> concat_;
  Batch<S> output_;
};

}  // namespace nasrl::nn::darts
