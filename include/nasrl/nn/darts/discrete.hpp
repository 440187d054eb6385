#pragma once
// The discretised supernet δ(α) (seed 001 §2, docs/design.md §7): the supernet's projection and
// stacking with a DiscreteCell (nasrl/nn/darts/discrete_cell.hpp) in place of each cell.

#include <cstddef>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "nasrl/nn/darts/discrete_cell.hpp"
#include "nasrl/nn/darts/supernet.hpp"

namespace nasrl::nn::darts {

// The discretised supernet: the same projection and stacking, DiscreteCells inside.
template <class S, class Set>
class DiscreteNetwork {
 public:
  using scalar_type = S;
  using op_set = Set;
  using CellType = DiscreteCell<S, Set>;
  using Projection = nn::Dense<S, Dynamic, Dynamic>;
  static constexpr int in_dim = Dynamic;
  static constexpr int out_dim = Dynamic;

  DiscreteNetwork(Projection projection, std::vector<CellType> cells)
      : projection_(std::move(projection)), cells_(std::move(cells)) {
    core::require(!cells_.empty(), "DiscreteNetwork: no cells, expected at least one");
    for (std::size_t k = 0; k < cells_.size(); ++k) {
      core::require(cells_[k].input_size() == projection_.output_size() &&
                        cells_[k].num_inputs() == cells_[0].num_inputs(),
                    "DiscreteNetwork: cell ", k, " has width ", cells_[k].input_size(), " and ",
                    cells_[k].num_inputs(), " input(s), expected width ", projection_.output_size(),
                    " and ", cells_[0].num_inputs());
    }
    outputs_.resize(cells_.size() + 1);
    output_grads_.resize(cells_.size() + 1);
  }

  [[nodiscard]] Index input_size() const { return projection_.input_size(); }
  [[nodiscard]] Index output_size() const { return projection_.output_size(); }
  [[nodiscard]] Index num_cells() const { return Index(cells_.size()); }
  [[nodiscard]] CellType& cell(Index k) { return cells_.at(std::size_t(k)); }
  [[nodiscard]] const CellType& cell(Index k) const { return cells_.at(std::size_t(k)); }
  [[nodiscard]] Projection& projection() { return projection_; }

  template <class Derived>
  const Batch<S>& forward(const Eigen::MatrixBase<Derived>& x) {
    require_rows(x, input_size(), "DiscreteNetwork::forward");
    outputs_[0] = projection_.forward(x);
    const Index inputs = cells_[0].num_inputs();
    for (Index k = 0; k < num_cells(); ++k) {
      auto& cell = cells_[std::size_t(k)];
      if (inputs == 1)
        outputs_[std::size_t(k + 1)] = cell.forward(outputs_[std::size_t(k)]);
      else
        outputs_[std::size_t(k + 1)] = cell.forward(outputs_[source(k, 0)], outputs_[source(k, 1)]);
    }
    return outputs_.back();
  }

  template <class Derived>
  const Batch<S>& backward(const Eigen::MatrixBase<Derived>& dy) {
    const Index batch = outputs_.back().cols();
    core::require(dy.rows() == output_size() && dy.cols() == batch,
                  "DiscreteNetwork::backward: gradient is ", dy.rows(), "x", dy.cols(),
                  ", expected ", output_size(), "x", batch,
                  " (the shape of the last forward output)");
    for (auto& grad : output_grads_) grad.setZero(output_size(), batch);
    output_grads_.back() = dy;
    const Index inputs = cells_[0].num_inputs();
    for (Index k = num_cells() - 1; k >= 0; --k) {
      auto& cell = cells_[std::size_t(k)];
      cell.backward(output_grads_[std::size_t(k + 1)]);
      for (Index input = 0; input < inputs; ++input)
        output_grads_[source(k, input)] += cell.input_gradient(input);
    }
    return projection_.backward(output_grads_[0]);
  }

  [[nodiscard]] const Batch<S>& output() const { return outputs_.back(); }

  template <class F>
  void visit_params(F&& f) {
    projection_.visit_params(f);
    for (auto& cell : cells_) cell.visit_params(f);
  }

  [[nodiscard]] std::string to_string() const {
    std::ostringstream text;
    text << "discrete network: projection " << input_size() << " -> " << output_size() << ", "
         << num_cells() << " cell(s)\n";
    for (std::size_t k = 0; k < cells_.size(); ++k)
      text << "cell " << k << " " << cells_[k].to_string();
    return text.str();
  }

  // One cluster per cell; the stacked outputs feed the next cells' inputs.
  [[nodiscard]] std::string to_dot(const std::string& graph_name = "network") const {
    std::ostringstream dot;
    dot << "digraph " << graph_name << " {\n  rankdir=LR;\n  obs [shape=box];\n"
        << "  projection [shape=box, label=\"projection " << input_size() << " -> " << output_size()
        << "\"];\n  obs -> projection;\n";
    const Index inputs = cells_[0].num_inputs();
    // Streamed rather than concatenated: GCC 12 reports a false -Wrestrict on string operator+.
    auto stacked = [](Index index) {
      std::ostringstream name;
      if (index == 0)
        name << "projection";
      else
        name << "c" << index - 1 << "_out";
      return name.str();
    };
    for (Index k = 0; k < num_cells(); ++k) {
      std::ostringstream prefix;
      prefix << "c" << k << "_";
      dot << "  subgraph cluster_" << k << " {\n    label=\"cell " << k << "\";\n";
      cells_[std::size_t(k)].write_dot_body(dot, prefix.str(), "    ");
      dot << "  }\n";
      for (Index input = 0; input < inputs; ++input)
        dot << "  " << stacked(Index(source(k, input))) << " -> " << prefix.str() << "in" << input
            << ";\n";
    }
    dot << "}\n";
    return dot.str();
  }

 private:
  [[nodiscard]] std::size_t source(Index k, Index input) const {
    return std::size_t(cell_source(k, cells_[0].num_inputs(), input));
  }

  Projection projection_;
  std::vector<CellType> cells_;
  std::vector<Batch<S>> outputs_;
  std::vector<Batch<S>> output_grads_;
};

template <class S, int I, class Set>
[[nodiscard]] DiscreteNetwork<S, Set> discretize(const Supernet<S, I, Set>& net, Index keep,
                                                 core::Rng& rng) {
  typename DiscreteNetwork<S, Set>::Projection projection(net.input_size(), net.output_size());
  projection.init_orthogonal(rng, 1.0);
  std::vector<DiscreteCell<S, Set>> cells;
  for (Index k = 0; k < net.num_cells(); ++k) cells.push_back(discretize(net.cell(k), keep, rng));
  return DiscreteNetwork<S, Set>(std::move(projection), std::move(cells));
}

template <class S, int I, class Set>
[[nodiscard]] DiscreteNetwork<S, Set> discretize_with_weights(const Supernet<S, I, Set>& net,
                                                              Index keep) {
  std::vector<DiscreteCell<S, Set>> cells;
  for (Index k = 0; k < net.num_cells(); ++k)
    cells.push_back(discretize_with_weights(net.cell(k), keep));
  return DiscreteNetwork<S, Set>(net.projection(), std::move(cells));
}

}  // namespace nasrl::nn::darts
