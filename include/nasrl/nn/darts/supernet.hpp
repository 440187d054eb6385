#pragma once
// Supernet: an input projection (obs -> D) followed by K stacked cells, usable as a policy torso
// (a Layer: forward(x) -> const ref, backward(dy) -> dL/dx). With two-input cells, cell k reads
// the outputs of cells k-2 and k-1, where the projection stands in for missing predecessors.
// visit_arch_params (α) and visit_weight_params (θ) let a trainer give α its own learning rate.

#include <cstddef>
#include <sstream>
#include <string>
#include <vector>

#include "nasrl/nn/darts/cell.hpp"

namespace nasrl::nn::darts {

struct SupernetConfig {
  Index input_size = 0;  // observation dimension
  Index num_cells = 1;   // K
  CellConfig cell{};

  void validate() const {
    core::require(input_size > 0, "SupernetConfig: input_size ", input_size,
                  ", expected a positive observation dimension");
    core::require(num_cells >= 1, "SupernetConfig: num_cells ", num_cells, ", expected >= 1");
    cell.validate();
  }
};

// One softmax weight of one op on one edge, for logging.
struct ArchWeight {
  Index cell = 0;
  Index node = 0;  // intermediate node the edge enters
  Index from = 0;  // source state: 0..num_inputs-1 the cell inputs, then the nodes
  std::string_view op;
  double weight = 0.0;

  // A CSV column name such as "c0_n1_from2_dense_relu".
  [[nodiscard]] std::string column_name() const {
    std::ostringstream name;
    name << "c" << cell << "_n" << node << "_from" << from << "_" << op;
    return name.str();
  }
};

// Index of the stacked output (0 = projection, k + 1 = cell k) that feeds input `input` of cell k.
[[nodiscard]] constexpr Index cell_source(Index cell, Index num_inputs, Index input) {
  const Index back = num_inputs - input;  // input 0 of a two-input cell reaches two cells back
  return cell + 1 - back < 0 ? 0 : cell + 1 - back;
}

template <class S, int I, class Set = DefaultOpSet>
class Supernet {
 public:
  using scalar_type = S;
  using op_set = Set;
  using CellType = Cell<S, I, Set>;
  using Projection = nn::Dense<S, Dynamic, Dynamic>;
  static constexpr int in_dim = Dynamic;
  static constexpr int out_dim = Dynamic;

  explicit Supernet(const SupernetConfig& config)
      : config_((config.validate(), config)), projection_(config.input_size, config.cell.width) {
    for (Index k = 0; k < config.num_cells; ++k) cells_.emplace_back(config.cell);
    outputs_.resize(std::size_t(config.num_cells + 1));
    output_grads_.resize(std::size_t(config.num_cells + 1));
  }

  void init(core::Rng& rng) {
    projection_.init_orthogonal(rng, 1.0);
    for (auto& cell : cells_) cell.init(rng);
  }

  [[nodiscard]] const SupernetConfig& config() const { return config_; }
  [[nodiscard]] Index input_size() const { return config_.input_size; }
  [[nodiscard]] Index output_size() const { return config_.cell.width; }
  [[nodiscard]] Index num_cells() const { return config_.num_cells; }
  [[nodiscard]] CellType& cell(Index k) { return cells_[checked_cell(k)]; }
  [[nodiscard]] const CellType& cell(Index k) const { return cells_[checked_cell(k)]; }
  [[nodiscard]] Projection& projection() { return projection_; }
  [[nodiscard]] const Projection& projection() const { return projection_; }

  void set_temperature(double temperature) {
    for (auto& cell : cells_) cell.set_temperature(temperature);
    config_.cell.temperature = temperature;
  }

  template <class Derived>
  const Batch<S>& forward(const Eigen::MatrixBase<Derived>& x) {
    require_rows(x, config_.input_size, "Supernet::forward");
    outputs_[0] = projection_.forward(x);
    const Index inputs = config_.cell.num_inputs;
    for (Index k = 0; k < config_.num_cells; ++k) {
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
                  "Supernet::backward: gradient is ", dy.rows(), "x", dy.cols(), ", expected ",
                  output_size(), "x", batch, " (the shape of the last forward output)");
    for (auto& grad : output_grads_) grad.setZero(output_size(), batch);
    output_grads_.back() = dy;
    const Index inputs = config_.cell.num_inputs;
    for (Index k = config_.num_cells - 1; k >= 0; --k) {
      auto& cell = cells_[std::size_t(k)];
      cell.backward(output_grads_[std::size_t(k + 1)]);
      for (Index input = 0; input < inputs; ++input)
        output_grads_[source(k, input)] += cell.input_gradient(input);
    }
    return projection_.backward(output_grads_[0]);
  }

  [[nodiscard]] const Batch<S>& output() const { return outputs_.back(); }

  template <class F>
  void visit_weight_params(F&& f) {
    projection_.visit_params(f);
    for (auto& cell : cells_) cell.visit_weight_params(f);
  }
  template <class F>
  void visit_arch_params(F&& f) {
    for (auto& cell : cells_) cell.visit_arch_params(f);
  }
  template <class F>
  void visit_params(F&& f) {
    visit_weight_params(f);
    visit_arch_params(f);
  }

  // softmax(α / τ) of every op on every edge, cells in order, then nodes, sources, ops.
  [[nodiscard]] std::vector<ArchWeight> arch_weights() const {
    std::vector<ArchWeight> result;
    const Index inputs = config_.cell.num_inputs;
    for (Index k = 0; k < config_.num_cells; ++k)
      for (Index node = 0; node < I; ++node)
        for (Index from = 0; from < inputs + node; ++from) {
          const Vector<S> weights = cells_[std::size_t(k)].edge(node, from).weights();
          for (std::size_t o = 0; o < Set::size; ++o)
            result.push_back({k, node, from, Set::names[o], double(weights(Index(o)))});
        }
    return result;
  }

 private:
  [[nodiscard]] std::size_t checked_cell(Index k) const {
    core::require(k >= 0 && k < config_.num_cells, "Supernet::cell: index ", k, ", expected 0..",
                  config_.num_cells - 1);
    return std::size_t(k);
  }
  [[nodiscard]] std::size_t source(Index k, Index input) const {
    return std::size_t(cell_source(k, config_.cell.num_inputs, input));
  }

  SupernetConfig config_;
  Projection projection_;
  std::vector<CellType> cells_;
  std::vector<Batch<S>> outputs_;       // 0: projection, k + 1: cell k
  std::vector<Batch<S>> output_grads_;  // dL/d outputs_
};

}  // namespace nasrl::nn::darts
