#include <catch2/catch.hpp>
#include <nasrl/nn/darts/discrete.hpp>

using namespace nasrl;
using namespace nasrl::nn::darts;
using nasrl::core::Rng;

namespace {

constexpr std::size_t zero = DefaultOpSet::zero_index;
constexpr std::size_t skip = DefaultOpSet::index_of<SkipOp>;
constexpr std::size_t dense_relu = DefaultOpSet::index_of<DenseReluOp>;
constexpr std::size_t dense_tanh = DefaultOpSet::index_of<DenseTanhOp>;
constexpr std::size_t dense = DefaultOpSet::index_of<DenseOp>;
constexpr std::size_t relu = DefaultOpSet::index_of<ReluOp>;
constexpr std::size_t tanh_op = DefaultOpSet::index_of<TanhOp>;

struct HandSetEdge {
  Index node, from;
  std::size_t op;
  double strength;  // α of that op; ZeroOp gets a larger α on every edge
};

// Two inputs, three nodes. Per node the kept edges at K = 2 are marked.
const std::vector<HandSetEdge> hand_set = {
    {0, 0, dense_relu, 3.0},  // kept
    {0, 1, tanh_op, 1.0},     // kept
    {1, 0, skip, 1.0},        //
    {1, 1, dense, 4.0},       // kept
    {1, 2, relu, 2.5},        // kept
    {2, 0, dense_tanh, 2.0},  //
    {2, 1, relu, 0.5},        //
    {2, 2, skip, 3.0},        // kept
    {2, 3, dense_relu, 5.0},  // kept
};

void set_hand_alpha(Cell<double, 3>& cell) {
  for (const auto& e : hand_set) {
    auto& alpha = cell.edge(e.node, e.from).alpha.value;
    alpha.setZero();
    alpha(Index(zero), 0) = 6.0;
    alpha(Index(e.op), 0) = e.strength;
  }
}

Matrix<double> random_matrix(Index rows, Index cols, Rng& rng) {
  Matrix<double> m(rows, cols);
  for (Index k = 0; k < m.size(); ++k) m.data()[k] = rng.normal();
  return m;
}

// Makes every supernet edge (numerically exactly) one-hot: the discrete op on kept edges, ZeroOp
// on the others. exp(-1000) underflows to 0, so the other ops get weight 0 exactly.
template <int I>
void make_one_hot(Cell<double, I>& cell, const DiscreteCell<double, DefaultOpSet>& discrete) {
  for (Index node = 0; node < I; ++node)
    for (Index from = 0; from < cell.num_inputs() + node; ++from) {
      std::size_t op = zero;
      for (const auto& edge : discrete.nodes()[std::size_t(node)])
        if (edge.from == from) op = edge.op.index();
      auto& alpha = cell.edge(node, from).alpha.value;
      alpha.setZero();
      alpha(Index(op), 0) = 1000.0;
    }
}

}  // namespace

TEST_CASE("discretisation picks the argmax non-Zero op and the top-K edges", "[nn_darts]") {
  Cell<double, 3> cell({.width = 3, .num_inputs = 2});
  set_hand_alpha(cell);
  const auto chosen = choose_edges(cell, 2);
  REQUIRE(chosen.size() == 3);
  const std::vector<std::vector<std::pair<Index, std::size_t>>> expected = {
      {{0, dense_relu}, {1, tanh_op}}, {{1, dense}, {2, relu}}, {{2, skip}, {3, dense_relu}}};
  for (std::size_t node = 0; node < 3; ++node) {
    REQUIRE(chosen[node].size() == 2);
    for (std::size_t e = 0; e < 2; ++e) {
      INFO("node " << node << " edge " << e);
      REQUIRE(chosen[node][e].from == expected[node][e].first);
      REQUIRE(chosen[node][e].op == expected[node][e].second);
      REQUIRE(chosen[node][e].op != zero);
      const auto& mixed = cell.edge(Index(node), chosen[node][e].from);
      REQUIRE(chosen[node][e].probability == Approx(mixed.weights()(Index(chosen[node][e].op))));
    }
  }
  // ZeroOp has the largest weight on every edge and is still never chosen.
  for (const auto& e : hand_set)
    REQUIRE(cell.edge(e.node, e.from).weights().maxCoeff() ==
            cell.edge(e.node, e.from).weights()(Index(zero)));

  const auto one = choose_edges(cell, 1);
  REQUIRE(one[0].size() == 1);
  REQUIRE(one[0][0].from == 0);
  REQUIRE(one[1][0].from == 1);
  REQUIRE(one[2][0].from == 3);
  REQUIRE(one[2][0].op == dense_relu);

  const auto all = choose_edges(cell, 10);  // nodes with fewer edges keep all of them
  REQUIRE(all[0].size() == 2);
  REQUIRE(all[1].size() == 3);
  REQUIRE(all[2].size() == 4);
  REQUIRE(all[2][0].op == dense_tanh);
  REQUIRE(all[1][0].op == skip);

  REQUIRE_THROWS_WITH(choose_edges(cell, 0), Catch::Contains("K = 0"));
}

TEST_CASE("ties go to the first non-Zero op and the earlier source", "[nn_darts]") {
  Cell<double, 2> cell({.width = 2});  // α = 0: all ops equally likely
  const auto chosen = choose_edges(cell, 1);
  REQUIRE(chosen[0][0].from == 0);
  REQUIRE(chosen[0][0].op == skip);
  REQUIRE(chosen[1][0].from == 0);
  REQUIRE(chosen[1][0].op == skip);
}

TEST_CASE("a discrete cell prints as text and dot and has fewer parameters", "[nn_darts]") {
  Rng rng{1};
  Cell<double, 3> cell({.width = 3, .num_inputs = 2});
  cell.init(rng);
  set_hand_alpha(cell);
  auto discrete = discretize(cell, 2, rng);
  REQUIRE(discrete.num_nodes() == 3);
  REQUIRE(discrete.to_string() ==
          "cell: width 3, 2 input(s), 3 node(s)\n"
          "  node0 <- in0 (dense_relu), in1 (tanh)\n"
          "  node1 <- in1 (dense), node0 (relu)\n"
          "  node2 <- node0 (skip), node1 (dense_relu)\n"
          "  out = concat_dense\n");
  const std::string dot = discrete.to_dot();
  REQUIRE_THAT(dot, Catch::StartsWith("digraph cell {"));
  REQUIRE_THAT(dot, Catch::Contains("in0 -> node0 [label=\"dense_relu\"];"));
  REQUIRE_THAT(dot, Catch::Contains("node1 -> node2 [label=\"dense_relu\"];"));
  REQUIRE_THAT(dot, Catch::Contains("node2 -> out;"));
  REQUIRE_THAT(dot, !Catch::Contains("zero"));
  // Kept: 3 dense ops (12 each) + projection 9x3 + 3; the supernet has 3 dense ops on 9 edges.
  REQUIRE(core::num_params(discrete) == 3 * 12 + 27 + 3);
  REQUIRE(core::num_params(discrete) < core::num_params(cell));
}

TEST_CASE("discrete forward equals the one-hot supernet forward with copied weights",
          "[nn_darts]") {
  for (CellOutput output : {CellOutput::concat_dense, CellOutput::last_node, CellOutput::sum})
    for (Index inputs : {1, 2}) {
      INFO("output " << to_string(output) << ", inputs " << inputs);
      Rng rng{2};
      Cell<double, 4> cell({.width = 3, .num_inputs = inputs, .output = output});
      cell.init(rng);
      cell.visit_arch_params([&](auto& alpha) { alpha.value = random_matrix(7, 1, rng); });
      auto copied = discretize_with_weights(cell, 2);
      auto fresh = discretize(cell, 2, rng);
      REQUIRE(copied.to_string() == fresh.to_string());
      make_one_hot(cell, copied);
      const Matrix<double> x0 = random_matrix(3, 5, rng), x1 = random_matrix(3, 5, rng);
      Matrix<double> expected, got, got_fresh;
      if (inputs == 1) {
        expected = cell.forward(x0);
        got = copied.forward(x0);
        got_fresh = fresh.forward(x0);
      } else {
        expected = cell.forward(x0, x1);
        got = copied.forward(x0, x1);
        got_fresh = fresh.forward(x0, x1);
      }
      REQUIRE(got.isApprox(expected, 1e-12));
      // Fresh weights are a different network with the same structure.
      REQUIRE_FALSE(got_fresh.isApprox(expected, 1e-3));
    }
}

TEST_CASE("a discretised supernet equals the one-hot supernet and prints as dot", "[nn_darts]") {
  for (Index inputs : {1, 2}) {
    Rng rng{3};
    Supernet<double, 3> net(
        {.input_size = 5, .num_cells = 3, .cell = {.width = 4, .num_inputs = inputs}});
    net.init(rng);
    net.visit_arch_params([&](auto& alpha) { alpha.value = random_matrix(7, 1, rng); });
    auto copied = discretize_with_weights(net, 2);
    auto fresh = discretize(net, 2, rng);
    REQUIRE(copied.num_cells() == 3);
    REQUIRE(core::num_params(fresh) == core::num_params(copied));
    REQUIRE(core::num_params(fresh) < core::num_params(net));
    for (Index k = 0; k < 3; ++k) make_one_hot(net.cell(k), copied.cell(k));
    const Matrix<double> x = random_matrix(5, 6, rng);
    const Matrix<double> expected = net.forward(x);
    REQUIRE(copied.forward(x).isApprox(expected, 1e-12));
    REQUIRE_FALSE(fresh.forward(x).isApprox(expected, 1e-3));

    const std::string dot = copied.to_dot();
    REQUIRE_THAT(dot, Catch::StartsWith("digraph network {"));
    REQUIRE_THAT(dot, Catch::Contains("subgraph cluster_2"));
    REQUIRE_THAT(dot, Catch::Contains("projection -> c0_in0;"));
    REQUIRE_THAT(dot, Catch::Contains(inputs == 1 ? "c1_out -> c2_in0;" : "c1_out -> c2_in1;"));
    if (inputs == 2) REQUIRE_THAT(dot, Catch::Contains("c0_out -> c2_in0;"));
    REQUIRE_THAT(copied.to_string(), Catch::Contains("cell 2 cell: width 4"));
  }
}

TEST_CASE("same seed gives the same discrete network", "[nn_darts]") {
  auto build = [] {
    Rng rng{4};
    Supernet<double, 2> net({.input_size = 3, .num_cells = 2, .cell = {.width = 3}});
    net.init(rng);
    net.visit_arch_params([&](auto& alpha) { alpha.value = random_matrix(7, 1, rng); });
    auto discrete = discretize(net, 1, rng);
    const Matrix<double> x = random_matrix(3, 4, rng);
    return std::pair{discrete.to_string(), Matrix<double>(discrete.forward(x))};
  };
  const auto [text_a, y_a] = build();
  const auto [text_b, y_b] = build();
  REQUIRE(text_a == text_b);
  REQUIRE(y_a == y_b);
}
