#pragma once
// StackedMlp<Scalar, Hidden>: a policy body of hidden layers of one run-time-shaped layer type
// (MaskedDense, GatheredDense, SoftmaxAttentionDense, ...), each carrying its activation, then a
// dense linear output layer — the shape of every architecture of seed 003 §3.3. TreeMlp builds
// one from binary-tree connectivities; attention policies are built from their layers directly:
//   std::vector<SoftmaxAttentionDense<float, Dynamic, Dynamic, Tanh>> hidden;
//   hidden.emplace_back(14, 64, attention); hidden.emplace_back(64, 64, attention);
//   StackedMlp<float, decltype(hidden)::value_type> policy(std::move(hidden), 4);

#include <cstddef>
#include <utility>
#include <vector>

#include "nasrl/core/error.hpp"
#include "nasrl/core/rng.hpp"
#include "nasrl/nn/dense.hpp"
#include "nasrl/nn/layer.hpp"

namespace nasrl::nn::sparse {

template <class Scalar, Layer Hidden>
class StackedMlp {
  static_assert(Hidden::in_dim == Dynamic && Hidden::out_dim == Dynamic,
                "StackedMlp: Hidden must have run-time shapes (in_dim = out_dim = Dynamic)");

 public:
  using scalar_type = Scalar;
  using HiddenLayer = Hidden;
  static constexpr int in_dim = Dynamic;
  static constexpr int out_dim = Dynamic;

  StackedMlp(std::vector<Hidden> hidden, Index outputs)
      : hidden_(std::move(hidden)),
        output_(hidden_.empty() ? 1 : hidden_.back().output_size(), outputs) {
    core::require(!hidden_.empty(), "StackedMlp: no hidden layer, expected >= 1");
    // Checked in a loop of its own: require() evaluates its message arguments eagerly.
    for (std::size_t l = 1; l < hidden_.size(); ++l)
      core::require(hidden_[l].input_size() == hidden_[l - 1].output_size(), "StackedMlp: layer ",
                    l, " reads ", hidden_[l].input_size(), " inputs but layer ", l - 1, " has ",
                    hidden_[l - 1].output_size(), " units");
  }

  [[nodiscard]] Index input_size() const { return hidden_.front().input_size(); }
  [[nodiscard]] Index output_size() const { return output_.output_size(); }
  [[nodiscard]] std::size_t num_hidden() const { return hidden_.size(); }
  Hidden& hidden(std::size_t l) { return hidden_.at(l); }
  const Hidden& hidden(std::size_t l) const { return hidden_.at(l); }
  Dense<Scalar>& output_layer() { return output_; }
  const Dense<Scalar>& output_layer() const { return output_; }

  [[nodiscard]] std::vector<Index> hidden_widths() const {
    std::vector<Index> widths;
    for (const auto& layer : hidden_) widths.push_back(layer.output_size());
    return widths;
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
