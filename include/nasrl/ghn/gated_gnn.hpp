#pragma once
// GatedGnn: the GHN-2 gated graph network over an ArchGraph (a chain).
//   embedding   h_v = E * [encode_width(out_v), encode_width(in_v)] + e   (Linear 2 -> Hid;
//               out_v, in_v: ArchGraph::feature and fan_in_feature, encoded against max_width)
//   each round  forward sweep v = 1 .. N-1:   h_v = GRU(MLP(h_{v-1}), h_v)
//               backward sweep v = N-2 .. 0:  h_v = GRU(MLP(h_{v+1}), h_v)
//   output      LayerNorm(h_v) for every node
// MLP = Linear(Hid, Hid)-ReLU-Linear(Hid, Hid)-ReLU; one MLP and one GRUCell are shared by both
// sweeps. The message of a node is the sum over its predecessors (successors) of MLP(h_u); on a
// chain that is a single term, and a node without predecessors (successors) is not updated in
// that sweep, as in GHN-2. A sweep uses the states already updated earlier in the same sweep.
//
// forward() is const and keeps everything backward() needs in the caller's Workspace; backward()
// only reads that Workspace and accumulates into the parameter gradients.

#include <algorithm>
#include <cstddef>
#include <vector>

#include "nasrl/core/init.hpp"
#include "nasrl/core/param.hpp"
#include "nasrl/core/rng.hpp"
#include "nasrl/ghn/arch_graph.hpp"
#include "nasrl/ghn/config.hpp"
#include "nasrl/nn/gru_cell.hpp"
#include "nasrl/nn/layer_norm.hpp"

namespace nasrl::ghn {

template <class Scalar, int Hid = 16, int Rounds = 1>
class GatedGnn {
  static_assert(Hid > 0 && Rounds >= 0, "GatedGnn: Hid must be positive, Rounds non-negative");

 public:
  using scalar_type = Scalar;
  // Dynamic storage: every GhnConfig shares one set of Eigen kernels.
  using State = Vector<Scalar>;
  using States = Matrix<Scalar>;
  using Gru = nn::GRUCell<Scalar, Hid, Hid>;
  using Norm = nn::LayerNorm<Scalar, Hid>;

  struct Step {
    std::size_t node = 0;
    std::size_t source = 0;
    State source_state;
    State hidden;   // after the first ReLU
    State message;  // after the second ReLU
    typename Gru::Workspace gru;
  };

  struct Workspace {
    std::vector<Scalar> features;  // encoded, two per node (output width, input width)
    States states;
    std::vector<Step> steps;
    std::size_t num_steps = 0;
    typename Norm::Workspace norm;
  };

  struct GradWorkspace {
    States state_grad;
    State hidden_grad;
    State message_grad;
    typename Gru::GradWorkspace gru;
    typename Norm::GradWorkspace norm;
  };

  // PyTorch's default initialisation for every Linear and the GRUCell; LayerNorm gain 1, bias 0.
  explicit GatedGnn(core::Rng& rng) {
    core::init_fan_in_uniform(embed_weight.value, rng, static_cast<Index>(shape_features));
    core::init_fan_in_uniform(embed_bias.value, rng, static_cast<Index>(shape_features));
    core::init_fan_in_uniform(message_weight1.value, rng, Hid);
    core::init_fan_in_uniform(message_bias1.value, rng, Hid);
    core::init_fan_in_uniform(message_weight2.value, rng, Hid);
    core::init_fan_in_uniform(message_bias2.value, rng, Hid);
    gru.init_uniform(rng);
  }

  // Node embeddings (Hid x num_nodes), kept in ws.
  const States& forward(const ArchGraph& graph, Index max_width, WidthEncoding encoding,
                        Workspace& ws) const {
    const std::size_t n = graph.num_nodes();
    ws.features.resize(shape_features * n);
    ws.states.resize(Hid, static_cast<Index>(n));
    const auto encoded = [&](Index width) {
      return static_cast<Scalar>(
          encode_width(static_cast<double>(width), static_cast<double>(max_width), encoding));
    };
    for (std::size_t v = 0; v < n; ++v) {
      const Scalar out_width = ws.features[shape_features * v] = encoded(graph.feature(v));
      const Scalar in_width = ws.features[shape_features * v + 1] =
          encoded(graph.fan_in_feature(v));
      Scalar* state = ws.states.col(static_cast<Index>(v)).data();
      for (Index i = 0; i < Hid; ++i)
        state[i] = embed_weight.value(i, 0) * out_width + embed_weight.value(i, 1) * in_width +
                   embed_bias.value(i, 0);
    }
    ws.num_steps = static_cast<std::size_t>(Rounds) * 2 * (n - 1);
    if (ws.steps.size() < ws.num_steps) ws.steps.resize(ws.num_steps);
    std::size_t k = 0;
    for (int round = 0; round < Rounds; ++round) {
      for (std::size_t v = 1; v < n; ++v) step(v, v - 1, ws.states, ws.steps[k++]);
      for (std::size_t v = n - 1; v-- > 0;) step(v, v + 1, ws.states, ws.steps[k++]);
    }
    return norm.forward(ws.states, ws.norm);
  }

  // output_grad: dL/d(embeddings), Hid x num_nodes of the forward pass of ws.
  template <class Derived>
  void backward(const Eigen::MatrixBase<Derived>& output_grad, const Workspace& ws,
                GradWorkspace& g) {
    g.state_grad = norm.backward(output_grad, ws.norm, g.norm);
    backward_steps(ws, g);
  }

  template <class F>
  void visit_params(F&& f) {
    visit_all(*this, f);
  }
  template <class F>
  void visit_params(F&& f) const {
    visit_all(*this, f);
  }

  static constexpr auto shape_features = static_cast<std::size_t>(node_features);
  core::Param<Scalar> embed_weight{Hid, static_cast<Index>(shape_features)};
  core::Param<Scalar, Dynamic, 1> embed_bias{Hid, 1};
  core::Param<Scalar> message_weight1{Hid, Hid};
  core::Param<Scalar, Dynamic, 1> message_bias1{Hid, 1};
  core::Param<Scalar> message_weight2{Hid, Hid};
  core::Param<Scalar, Dynamic, 1> message_bias2{Hid, 1};
  Gru gru;
  Norm norm;

 private:
  template <class Self, class F>
  static void visit_all(Self& self, F& f) {
    f(self.embed_weight);
    f(self.embed_bias);
    f(self.message_weight1);
    f(self.message_bias1);
    f(self.message_weight2);
    f(self.message_bias2);
    self.gru.visit_params(f);
    self.norm.visit_params(f);
  }

  // The message MLP and the embedding are Hid x Hid loops over plain storage: Eigen expressions
  // of vectors this short cost more to instantiate (in every program that trains a GHN) than
  // they save at run time.
  void step(std::size_t node, std::size_t source, States& states, Step& s) const {
    s.node = node;
    s.source = source;
    s.source_state = states.col(static_cast<Index>(source));
    linear_relu(message_weight1, message_bias1, s.source_state, s.hidden);
    linear_relu(message_weight2, message_bias2, s.hidden, s.message);
    states.col(static_cast<Index>(node)) =
        gru.forward(s.message, states.col(static_cast<Index>(node)), s.gru);
  }

  // y = max(W x + b, 0).
  static void linear_relu(const core::Param<Scalar>& weight,
                          const core::Param<Scalar, Dynamic, 1>& bias, const State& x, State& y) {
    y = bias.value;
    for (Index k = 0; k < Hid; ++k)
      for (Index i = 0; i < Hid; ++i) y[i] += weight.value(i, k) * x[k];
    for (Index i = 0; i < Hid; ++i) y[i] = std::max(y[i], Scalar(0));
  }

  // From dy (the gradient at the output of a linear_relu step, given its input x and output y):
  // accumulates the weight and bias gradients, overwrites dy by the pre-activation gradient and
  // adds W^T times it into dx.
  static void linear_relu_backward(core::Param<Scalar>& weight,
                                   core::Param<Scalar, Dynamic, 1>& bias, const State& x,
                                   const State& y, State& dy, Scalar* dx) {
    for (Index i = 0; i < Hid; ++i)
      if (!(y[i] > Scalar(0))) dy[i] = Scalar(0);
    for (Index k = 0; k < Hid; ++k) {
      Scalar sum = 0;
      for (Index i = 0; i < Hid; ++i) {
        weight.grad(i, k) += dy[i] * x[k];
        sum += weight.value(i, k) * dy[i];
      }
      dx[k] += sum;
    }
    for (Index i = 0; i < Hid; ++i) bias.grad(i, 0) += dy[i];
  }

  void backward_steps(const Workspace& ws, GradWorkspace& g) {
    for (std::size_t k = ws.num_steps; k-- > 0;) {
      const Step& s = ws.steps[k];
      const auto v = static_cast<Index>(s.node);
      const auto& dx = gru.backward(g.state_grad.col(v), s.gru, g.gru);
      g.state_grad.col(v) = g.gru.hidden_grad;
      g.message_grad = dx.col(0);
      g.hidden_grad.setZero(Hid);
      linear_relu_backward(message_weight2, message_bias2, s.hidden, s.message, g.message_grad,
                           g.hidden_grad.data());
      linear_relu_backward(message_weight1, message_bias1, s.source_state, s.hidden, g.hidden_grad,
                           g.state_grad.col(static_cast<Index>(s.source)).data());
    }
    for (std::size_t v = 0; v < ws.features.size() / shape_features; ++v) {
      const Scalar* grad = g.state_grad.col(static_cast<Index>(v)).data();
      for (Index i = 0; i < Hid; ++i) {
        embed_weight.grad(i, 0) += grad[i] * ws.features[shape_features * v];
        embed_weight.grad(i, 1) += grad[i] * ws.features[shape_features * v + 1];
        embed_bias.grad(i, 0) += grad[i];
      }
    }
  }
};

}  // namespace nasrl::ghn
