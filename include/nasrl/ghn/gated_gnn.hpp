#pragma once
// GatedGnn: the GHN-2 gated graph network over an ArchGraph (a chain).
//   embedding   h_v = E * (feature_v * feature_scale) + e            (Linear 1 -> Hid)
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

#include <cstddef>
#include <vector>

#include "nasrl/core/init.hpp"
#include "nasrl/core/param.hpp"
#include "nasrl/core/rng.hpp"
#include "nasrl/ghn/arch_graph.hpp"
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
    std::vector<Scalar> features;  // scaled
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
    core::init_fan_in_uniform(embed_weight.value, rng, 1);
    core::init_fan_in_uniform(embed_bias.value, rng, 1);
    core::init_fan_in_uniform(message_weight1.value, rng, Hid);
    core::init_fan_in_uniform(message_bias1.value, rng, Hid);
    core::init_fan_in_uniform(message_weight2.value, rng, Hid);
    core::init_fan_in_uniform(message_bias2.value, rng, Hid);
    gru.init_uniform(rng);
  }

  // Node embeddings (Hid x num_nodes), kept in ws.
  const States& forward(const ArchGraph& graph, Scalar feature_scale, Workspace& ws) const {
    const std::size_t n = graph.num_nodes();
    ws.features.resize(n);
    ws.states.resize(Hid, static_cast<Index>(n));
    for (std::size_t v = 0; v < n; ++v) {
      ws.features[v] = static_cast<Scalar>(graph.feature(v)) * feature_scale;
      ws.states.col(static_cast<Index>(v)) =
          embed_weight.value.col(0) * ws.features[v] + embed_bias.value.col(0);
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
    for (std::size_t k = ws.num_steps; k-- > 0;) {
      const Step& s = ws.steps[k];
      const auto v = static_cast<Index>(s.node);
      const auto& dx = gru.backward(g.state_grad.col(v), s.gru, g.gru);
      g.state_grad.col(v) = g.gru.hidden_grad;
      g.message_grad =
          dx.col(0).cwiseProduct((s.message.array() > Scalar(0)).matrix().template cast<Scalar>());
      message_weight2.grad.noalias() += g.message_grad * s.hidden.transpose();
      message_bias2.grad += g.message_grad;
      g.hidden_grad.noalias() = message_weight2.value.transpose() * g.message_grad;
      g.hidden_grad.array() *= (s.hidden.array() > Scalar(0)).template cast<Scalar>();
      message_weight1.grad.noalias() += g.hidden_grad * s.source_state.transpose();
      message_bias1.grad += g.hidden_grad;
      g.state_grad.col(static_cast<Index>(s.source)).noalias() +=
          message_weight1.value.transpose() * g.hidden_grad;
    }
    for (std::size_t v = 0; v < ws.features.size(); ++v) {
      embed_weight.grad.col(0) += g.state_grad.col(static_cast<Index>(v)) * ws.features[v];
      embed_bias.grad.col(0) += g.state_grad.col(static_cast<Index>(v));
    }
  }

  template <class F>
  void visit_params(F&& f) {
    visit_all(*this, f);
  }
  template <class F>
  void visit_params(F&& f) const {
    visit_all(*this, f);
  }

  core::Param<Scalar, Dynamic, 1> embed_weight{Hid, 1};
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

  void step(std::size_t node, std::size_t source, States& states, Step& s) const {
    s.node = node;
    s.source = source;
    s.source_state = states.col(static_cast<Index>(source));
    s.hidden.noalias() = message_weight1.value * s.source_state;
    s.hidden = (s.hidden + message_bias1.value).cwiseMax(Scalar(0));
    s.message.noalias() = message_weight2.value * s.hidden;
    s.message = (s.message + message_bias2.value).cwiseMax(Scalar(0));
    states.col(static_cast<Index>(node)) =
        gru.forward(s.message, states.col(static_cast<Index>(node)), s.gru);
  }
};

}  // namespace nasrl::ghn
