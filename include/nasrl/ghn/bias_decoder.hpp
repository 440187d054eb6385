#pragma once
// The GHN's bias decoder, from bias-node embeddings to policy biases:
// Linear(hid -> Db)-ReLU-Linear(Db -> 2*T), read as 2 x T (T = max_tile); a bias of size out is
// tanh(0.2 * row 1 [0:out]), repeated beyond T.

#include <algorithm>
#include <cmath>

#include "nasrl/core/init.hpp"
#include "nasrl/core/param.hpp"
#include "nasrl/core/rng.hpp"
#include "nasrl/ghn/config.hpp"
#include "nasrl/nn/linear_relu.hpp"
#include "nasrl/nn/loops.hpp"

namespace nasrl::ghn {

template <class Scalar, GhnConfig Config = GhnConfig{}>
class BiasDecoder {
 public:
  static constexpr int hid = Config.hidden;
  static constexpr int db = Config.bias_hidden;
  static constexpr Index tile = Config.max_tile;
  using Nodes = Matrix<Scalar>;

  struct Workspace {
    Matrix<Scalar> hidden;  // after the ReLU, one column per bias node
    Matrix<Scalar> values;  // tile x nodes: tanh outputs, first min(out, tile) rows
    Vector<Scalar> full;    // decode_full only
  };
  struct GradWorkspace {
    Matrix<Scalar> hidden_grad;
    Nodes input_grad;
    Vector<Scalar> row;
  };

  explicit BiasDecoder(core::Rng& rng) {
    out_weight.resize(db, 2 * tile);
    out_bias.resize(2 * tile, 1);
    hidden_layer.init_fan_in_uniform(rng);
    core::init_fan_in_uniform(out_weight.value, rng, db);
    core::init_fan_in_uniform(out_bias.value, rng, db);
  }

  void features(const Nodes& nodes, Workspace& ws) const {
    hidden_layer.forward(nodes, ws.hidden);
    ws.values.resize(tile, nodes.cols());
  }

  template <class Target>
  void decode(Index node, Workspace& ws, Target& target) const {
    const Index n = std::min<Index>(target.size(), tile);
    Scalar* values = ws.values.col(node).data();
    outputs(ws.hidden.col(node).data(), tile, n, values);
    nn::loops::tanh_in_place(values, n, Scalar(0.2));
    scatter(ws.values.col(node), target);
  }

  template <class Target>
  void decode_full(Index node, Workspace& ws, Target& target) const {
    ws.full.resize(2 * tile);
    outputs(ws.hidden.col(node).data(), 0, 2 * tile, ws.full.data());
    const Index n = std::min<Index>(target.size(), tile);
    Scalar* values = ws.values.col(node).data();
    std::copy_n(ws.full.data() + tile, n, values);
    nn::loops::tanh_in_place(values, n, Scalar(0.2));
    scatter(ws.values.col(node), target);
  }

  // Sizes the gradient workspace for `nodes` bias nodes; call before backward_block.
  static void begin_backward(Index nodes, GradWorkspace& g) { g.hidden_grad.resize(db, nodes); }

  // Accumulates the last Linear's gradients from dL/dtarget and sets hidden_grad.col(node).
  template <class Grad>
  void backward_block(Index node, const Workspace& ws, const Grad& target_grad, GradWorkspace& g) {
    const Index n = std::min<Index>(target_grad.size(), tile);
    g.row.setZero(tile);
    for (Index j = 0; j < target_grad.size(); ++j) g.row(j % tile) += target_grad(j);
    const Scalar* values = ws.values.col(node).data();
    Scalar* du = g.row.data();
    for (Index j = 0; j < n; ++j) {
      du[j] *= Scalar(0.2) * (Scalar(1) - values[j] * values[j]);
      out_bias.grad(tile + j, 0) += du[j];
    }
    nn::loops::add_outer(out_weight.grad.col(tile).data(), db, n, db, ws.hidden.col(node).data(),
                         du);
    nn::loops::times(out_weight.value.col(tile).data(), db, n, db, du,
                     g.hidden_grad.col(node).data());
  }

  void backward_features(const Nodes& nodes, const Workspace& ws, GradWorkspace& g) {
    hidden_layer.backward(nodes, ws.hidden, g.hidden_grad, g.input_grad);
  }

  template <class F>
  void visit_params(F&& f) {
    visit_all(*this, f);
  }
  template <class F>
  void visit_params(F&& f) const {
    visit_all(*this, f);
  }

  nn::LinearRelu<Scalar> hidden_layer{hid, db};
  core::Param<Scalar> out_weight;            // db x 2*tile, transposed
  core::Param<Scalar, Dynamic, 1> out_bias;  // 2*tile

 private:
  // Outputs [first, first + n) of the last Linear for the hidden activations of one node.
  void outputs(const Scalar* hidden, Index first, Index n, Scalar* out) const {
    nn::loops::transposed_times(out_weight.value.col(first).data(), db, n, db, hidden, out);
    for (Index j = 0; j < n; ++j) out[j] += out_bias.value(first + j, 0);
  }

  template <class Values, class Target>
  static void scatter(const Values& values, Target& target) {
    for (Index j = 0; j < target.size(); ++j) target(j) = values(j % tile);
  }

  template <class Self, class F>
  static void visit_all(Self& self, F& f) {
    self.hidden_layer.visit_params(f);
    f(self.out_weight);
    f(self.out_bias);
  }
};

}  // namespace nasrl::ghn
