#pragma once
// TreeMlp: an explicitly sparse policy body, hidden layers of given connectivities (e.g.
// binary_tree(14, {2, 2, 2}, 10)) with activation Act, then a dense linear output layer. Hidden
// is MaskedDense (the default: faster for training batches, ~0.75x the time of GatheredDense
// for forward+backward at batch 2048) or GatheredDense (faster for single-sample inference,
// ~0.4x at batch 1); benchmarks/README.md "sparse" has the figures.

#include <cstddef>
#include <type_traits>
#include <vector>

#include "nasrl/core/rng.hpp"
#include "nasrl/nn/activation.hpp"
#include "nasrl/nn/dense.hpp"
#include "nasrl/nn/layer.hpp"
#include "nasrl/nn/sparse/connectivity.hpp"
#include "nasrl/nn/sparse/gathered_dense.hpp"
#include "nasrl/nn/sparse/masked_dense.hpp"

namespace nasrl::nn::sparse {

template <class Scalar, class Act = Tanh, class Hidden = MaskedDense<Scalar, Dynamic, Dynamic, Act>>
class TreeMlp {
  static_assert(std::is_same_v<Hidden, GatheredDense<Scalar, Act>> ||
                    std::is_same_v<Hidden, MaskedDense<Scalar, Dynamic, Dynamic, Act>>,
                "TreeMlp: Hidden must be GatheredDense or MaskedDense of Scalar and Act");

 public:
  using scalar_type = Scalar;
  static constexpr int in_dim = Dynamic;
  static constexpr int out_dim = Dynamic;

  TreeMlp(const std::vector<Connectivity>& hidden, Index outputs)
      : output_(hidden.empty() ? 1 : hidden.back().outputs(), outputs) {
    core::require(!hidden.empty(), "TreeMlp: no hidden layer, expected >= 1 connectivity");
    // Checked in a loop of its own: require() evaluates its message arguments eagerly.
    for (std::size_t l = 1; l < hidden.size(); ++l)
      core::require(hidden[l].inputs == hidden[l - 1].outputs(), "TreeMlp: layer ", l, " reads ",
                    hidden[l].inputs, " inputs but layer ", l - 1, " has ", hidden[l - 1].outputs(),
                    " units");
    for (std::size_t l = 0; l < hidden.size(); ++l) {
      if constexpr (std::is_same_v<Hidden, GatheredDense<Scalar, Act>>)
        hidden_.emplace_back(hidden[l]);
      else
        hidden_.emplace_back(hidden[l].template mask<Scalar>());
    }
  }

  [[nodiscard]] Index input_size() const { return hidden_.front().input_size(); }
  [[nodiscard]] Index output_size() const { return output_.output_size(); }
  [[nodiscard]] std::size_t num_hidden() const { return hidden_.size(); }
  Hidden& hidden(std::size_t l) { return hidden_.at(l); }
  Dense<Scalar>& output_layer() { return output_; }
  // Weights that exist (hidden connections plus the dense output matrix; biases not counted).
  [[nodiscard]] Index connections() const {
    Index count = output_.weight.size();
    for (const auto& layer : hidden_) count += layer.connections();
    return count;
  }

  void init_orthogonal(core::Rng& rng, double hidden_gain, double output_gain) {
    for (auto& layer : hidden_) layer.init_orthogonal(rng, hidden_gain);
    output_.init_orthogonal(rng, output_gain);
  }

  template <class Derived>
  const Batch<Scalar, Dynamic>& forward(const Eigen::MatrixBase<Derived>& x) {
    const Batch<Scalar, Dynamic>* h = &hidden_.front().forward(x);
    for (std::size_t l = 1; l < hidden_.size(); ++l) h = &hidden_[l].forward(*h);
    return output_.forward(*h);
  }

  template <class Derived>
  const Batch<Scalar, Dynamic>& backward(const Eigen::MatrixBase<Derived>& dy) {
    const Batch<Scalar, Dynamic>* g = &output_.backward(dy);
    for (std::size_t l = hidden_.size(); l-- > 0;) g = &hidden_[l].backward(*g);
    return *g;
  }

  template <class F>
  void visit_params(F&& f) {
    for (auto& layer : hidden_) layer.visit_params(f);
    output_.visit_params(f);
  }

 private:
  std::vector<Hidden> hidden_;
  Dense<Scalar> output_;
};

}  // namespace nasrl::nn::sparse
