#include <catch2/catch.hpp>
#include <cmath>
#include <nasrl/nn/darts/discrete.hpp>
#include <nasrl/nn/gradient_check.hpp>
#include <nasrl/nn/sequential.hpp>
#include <set>

#include "../support/layer_gradient_check.hpp"

using namespace nasrl;
using namespace nasrl::nn::darts;
using nasrl::core::Rng;

namespace {

// A user-defined op: y = s ⊙ x with a learnable per-feature scale s.
template <class S>
class Scale {
 public:
  using scalar_type = S;
  static constexpr std::string_view name = "scale";
  explicit Scale(Index width) : scale(width, 1) {}
  [[nodiscard]] Index width() const { return scale.rows(); }
  void init(Rng& rng) {
    for (Index i = 0; i < width(); ++i) scale.value(i, 0) = S(rng.uniform(0.5, 1.5));
  }
  const Batch<S>& forward(const Batch<S>& x) {
    input_ = x;
    output_ = scale.value.col(0).asDiagonal() * x;
    return output_;
  }
  const Batch<S>& backward(const Batch<S>& dy) {
    scale.grad.col(0) += (dy.array() * input_.array()).rowwise().sum().matrix();
    input_grad_ = scale.value.col(0).asDiagonal() * dy;
    return input_grad_;
  }
  [[nodiscard]] const Batch<S>& output() const { return output_; }
  template <class F>
  void visit_params(F&& f) {
    f(scale);
  }
  core::Param<S, Dynamic, 1> scale;

 private:
  Batch<S> input_, output_, input_grad_;
};
static_assert(Op<Scale<double>>);

using CustomOpSet = OpSet<ZeroOp, SkipOp, Scale, DenseTanhOp>;

Matrix<double> random_matrix(Index rows, Index cols, Rng& rng, double scale = 1.0) {
  Matrix<double> m(rows, cols);
  for (Index k = 0; k < m.size(); ++k) m.data()[k] = scale * rng.normal();
  return m;
}

template <class Model>
void randomize_alpha(Model& model, Rng& rng) {
  model.visit_arch_params([&](auto& alpha) { alpha.value = random_matrix(alpha.rows(), 1, rng); });
}

// Adapts an op (which takes a Batch by const reference) to check_model.
template <class O>
struct OpAsModel {
  O op;
  const Batch<double>& forward(const Batch<double>& x) { return op.forward(x); }
  const Batch<double>& backward(const Batch<double>& dy) { return op.backward(dy); }
  template <class F>
  void visit_params(F&& f) {
    op.visit_params(f);
  }
};

}  // namespace

TEMPLATE_TEST_CASE("every op passes the gradient check", "[nn_darts][grad]", ZeroOp<double>,
                   SkipOp<double>, DenseOp<double>, DenseReluOp<double>, DenseTanhOp<double>,
                   ReluOp<double>, TanhOp<double>, Scale<double>) {
  static_assert(Op<TestType>);
  Rng rng{1};
  OpAsModel<TestType> model{TestType(5)};
  model.op.init(rng);
  model.op.visit_params([&](auto& p) { p.value += random_matrix(p.rows(), p.cols(), rng, 0.1); });
  check_model(model, 5, 5, 4, 2);
  REQUIRE(model.op.width() == 5);
}

TEST_CASE("ops compute what their names say", "[nn_darts]") {
  Rng rng{3};
  const Batch<double> x = random_matrix(3, 4, rng);
  REQUIRE(ZeroOp<double>(3).forward(x).isZero(0));
  REQUIRE(SkipOp<double>(3).forward(x) == x);
  REQUIRE(ReluOp<double>(3).forward(x) == Batch<double>(x.cwiseMax(0.0)));
  REQUIRE(TanhOp<double>(3).forward(x).isApprox(Batch<double>(x.array().tanh().matrix())));
  DenseTanhOp<double> dense(3);
  dense.init(rng);
  const auto& layer = dense.layer();
  const Batch<double> expected =
      ((layer.weight.value * x).colwise() + layer.bias.value.col(0)).array().tanh().matrix();
  REQUIRE(dense.forward(x).isApprox(expected));
  REQUIRE_THROWS_WITH(SkipOp<double>(3).forward(random_matrix(4, 2, rng)),
                      Catch::Contains("input has 4 rows, expected the width 3"));
  REQUIRE_THROWS_WITH(DenseOp<double>(0), Catch::Contains("width 0"));
}

TEST_CASE("OpSet knows its ops, their order and names", "[nn_darts]") {
  STATIC_REQUIRE(DefaultOpSet::size == 7);
  STATIC_REQUIRE(DefaultOpSet::zero_index == 0);
  STATIC_REQUIRE(DefaultOpSet::index_of<SkipOp> == 1);
  STATIC_REQUIRE(DefaultOpSet::index_of<TanhOp> == 6);
  STATIC_REQUIRE(DefaultOpSet::contains<DenseReluOp>);
  STATIC_REQUIRE_FALSE(CustomOpSet::contains<DenseReluOp>);
  STATIC_REQUIRE(CustomOpSet::index_of<Scale> == 2);
  REQUIRE(DefaultOpSet::names[2] == "dense_relu");
  REQUIRE(CustomOpSet::names[2] == "scale");
}

TEST_CASE("MixedOp softmax weights sum to 1 and follow the temperature", "[nn_darts]") {
  Rng rng{4};
  MixedOp<double, DefaultOpSet> mixed(4);
  REQUIRE(mixed.weights().isApprox(Vector<double>::Constant(7, 1.0 / 7)));
  mixed.alpha.value = random_matrix(7, 1, rng, 3.0);
  double previous_max = 1.0;
  for (double temperature : {0.5, 1.0, 4.0, 100.0}) {
    mixed.set_temperature(temperature);
    const Vector<double> weights = mixed.weights();
    REQUIRE(weights.sum() == Approx(1.0).epsilon(1e-14));
    REQUIRE((weights.array() > 0).all());
    // A higher temperature flattens the distribution.
    REQUIRE(weights.maxCoeff() < previous_max);
    previous_max = weights.maxCoeff();
  }
  mixed.alpha.value(3, 0) = 1e4;  // large α stays finite (the softmax is shifted)
  mixed.set_temperature(1.0);
  REQUIRE(mixed.weights()(3) == Approx(1.0));
  REQUIRE_THROWS_WITH(mixed.set_temperature(0.0), Catch::Contains("temperature 0"));
}

TEST_CASE("MixedOp output is the softmax-weighted sum of its ops", "[nn_darts]") {
  Rng rng{5};
  MixedOp<double, CustomOpSet> mixed(3, 2.0);
  mixed.init(rng);
  mixed.alpha.value = random_matrix(4, 1, rng);
  const Batch<double> x = random_matrix(3, 5, rng);
  const Batch<double> y = mixed.forward(x);
  const Vector<double> p = mixed.weights();
  const Batch<double> expected =
      p(1) * x + p(2) * mixed.op<2>().forward(x) + p(3) * mixed.op<3>().forward(x);
  REQUIRE(y.isApprox(expected, 1e-14));
}

TEMPLATE_TEST_CASE("MixedOp gradients w.r.t. x, op weights and α", "[nn_darts][grad]", DefaultOpSet,
                   CustomOpSet) {
  Rng rng{6};
  for (double temperature : {1.0, 0.3}) {
    MixedOp<double, TestType> mixed(4, temperature);
    mixed.init(rng);
    mixed.alpha.value = random_matrix(Index(TestType::size), 1, rng);
    check_model(mixed, 4, 4, 3, 7);
    Index arch = 0;
    mixed.visit_arch_params([&](auto& p) { arch += p.size(); });
    REQUIRE(arch == Index(TestType::size));
  }
}

TEST_CASE("Cell passes the gradient check in every output mode, with 1 or 2 inputs",
          "[nn_darts][grad]") {
  for (CellOutput output : {CellOutput::concat_dense, CellOutput::last_node, CellOutput::sum})
    for (Index inputs : {1, 2}) {
      INFO("output " << to_string(output) << ", inputs " << inputs);
      Rng rng{8};
      Cell<double, 3> cell({.width = 3, .num_inputs = inputs, .output = output});
      cell.init(rng);
      randomize_alpha(cell, rng);
      REQUIRE(cell.num_edges() == 3 * inputs + 3);
      if (inputs == 1) {
        check_model(cell, 3, 3, 2, 9);
      } else {
        const Matrix<double> x0 = random_matrix(3, 2, rng), x1 = random_matrix(3, 2, rng);
        const Matrix<double> c = random_matrix(3, 2, rng);
        auto loss = [&] { return (cell.forward(x0, x1).array() * c.array()).sum(); };
        const auto params = nn::check_param_gradients(cell, loss, [&] { cell.backward(c); });
        INFO(params.worst);
        REQUIRE(params.passed(1e-6));
        core::zero_grad(cell);
        cell.forward(x0, x1);
        cell.backward(c);
        const Matrix<double> dx0 = cell.input_gradient(0), dx1 = cell.input_gradient(1);
        const auto g0 = nn::check_input_gradient(x0, dx0, [&](const Matrix<double>& probe) {
          return (cell.forward(probe, x1).array() * c.array()).sum();
        });
        const auto g1 = nn::check_input_gradient(x1, dx1, [&](const Matrix<double>& probe) {
          return (cell.forward(x0, probe).array() * c.array()).sum();
        });
        INFO(g0.worst << " / " << g1.worst);
        REQUIRE(g0.passed(1e-6));
        REQUIRE(g1.passed(1e-6));
      }
    }
}

TEST_CASE("a cell over a user-defined op set passes the gradient check", "[nn_darts][grad]") {
  Rng rng{10};
  Cell<double, 2, CustomOpSet> cell({.width = 4});
  cell.init(rng);
  randomize_alpha(cell, rng);
  check_model(cell, 4, 4, 3, 11);
}

TEST_CASE("Supernet is a Layer torso and passes the gradient check", "[nn_darts][grad]") {
  STATIC_REQUIRE(nn::Layer<Supernet<double, 2>>);
  STATIC_REQUIRE(nn::Layer<DiscreteNetwork<double, DefaultOpSet>>);
  for (Index inputs : {1, 2}) {
    INFO("inputs " << inputs);
    Rng rng{12};
    Supernet<double, 2> net(
        {.input_size = 5, .num_cells = 3, .cell = {.width = 3, .num_inputs = inputs}});
    net.init(rng);
    randomize_alpha(net, rng);
    check_model(net, 5, 3, 2, 13);
  }
}

TEST_CASE("a linear head after the supernet trains through it", "[nn_darts][grad]") {
  Rng rng{14};
  nn::Sequential<Supernet<double, 2>, nn::Dense<double>> policy(
      Supernet<double, 2>({.input_size = 4, .num_cells = 2, .cell = {.width = 3}}),
      nn::Dense<double>(3, 2));
  policy.layer<0>().init(rng);
  policy.layer<1>().init_orthogonal(rng, 0.1);
  randomize_alpha(policy.layer<0>(), rng);
  check_model(policy, 4, 2, 3, 15);
}

TEST_CASE("arch and weight visitors partition the parameters", "[nn_darts]") {
  Supernet<double, 3> net({.input_size = 6, .num_cells = 2, .cell = {.width = 4, .num_inputs = 2}});
  std::set<const void*> arch, weights;
  net.visit_arch_params([&](auto& p) { arch.insert(&p); });
  net.visit_weight_params([&](auto& p) { weights.insert(&p); });
  Index all = 0;
  net.visit_params([&](auto& p) {
    ++all;
    REQUIRE(arch.count(&p) + weights.count(&p) == 1);
  });
  REQUIRE(all == Index(arch.size() + weights.size()));
  // 2 cells x (2 + 3 + 4) edges, one α vector each.
  REQUIRE(arch.size() == 18);
  Index arch_entries = 0;
  net.visit_arch_params([&](auto& p) { arch_entries += p.size(); });
  REQUIRE(arch_entries == 18 * 7);
}

TEST_CASE("arch_weights lists every edge and op, each edge summing to 1", "[nn_darts]") {
  Rng rng{16};
  Supernet<double, 2> net({.input_size = 3, .num_cells = 2, .cell = {.width = 2}});
  randomize_alpha(net, rng);
  const auto rows = net.arch_weights();
  REQUIRE(rows.size() == 2 * 3 * 7);
  for (std::size_t edge = 0; edge < rows.size() / 7; ++edge) {
    double sum = 0;
    for (std::size_t o = 0; o < 7; ++o) {
      sum += rows[edge * 7 + o].weight;
      REQUIRE(rows[edge * 7 + o].op == DefaultOpSet::names[o]);
    }
    REQUIRE(sum == Approx(1.0).epsilon(1e-12));
  }
  REQUIRE(rows[7 * 2 + 3].column_name() == "c0_n1_from1_dense_tanh");
  REQUIRE(rows.back().column_name() == "c1_n1_from1_tanh");
  REQUIRE(rows[9].weight == Approx(net.cell(0).edge(1, 0).weights()(2)));
}

TEST_CASE("DiscreteNetwork passes the gradient check", "[nn_darts][grad]") {
  for (Index inputs : {1, 2}) {
    Rng rng{17};
    Supernet<double, 3> net(
        {.input_size = 4, .num_cells = 2, .cell = {.width = 3, .num_inputs = inputs}});
    randomize_alpha(net, rng);
    auto discrete = discretize(net, 2, rng);
    check_model(discrete, 4, 3, 3, 18);
  }
}

TEST_CASE("shape errors name the sizes", "[nn_darts]") {
  Rng rng{19};
  Cell<double, 2> one({.width = 3});
  REQUIRE_THROWS_WITH(one.forward(random_matrix(3, 2, rng), random_matrix(3, 2, rng)),
                      Catch::Contains("the cell has 1 input"));
  REQUIRE_THROWS_WITH(one.forward(random_matrix(2, 2, rng)),
                      Catch::Contains("input has 2 rows, expected 3"));
  one.forward(random_matrix(3, 2, rng));
  REQUIRE_THROWS_WITH(one.backward(random_matrix(3, 5, rng)),
                      Catch::Contains("gradient is 3x5, expected 3x2"));
  REQUIRE_THROWS_WITH(one.edge(1, 2), Catch::Contains("source 2 of node 1, expected 0..1"));
  REQUIRE_THROWS_WITH((Cell<double, 2>({.width = 3, .num_inputs = 3})),
                      Catch::Contains("num_inputs 3, expected 1 or 2"));
  REQUIRE_THROWS_WITH((Supernet<double, 2>({.input_size = 0})), Catch::Contains("input_size 0"));
}

TEST_CASE("float supernet and its discretisation agree with double", "[nn_darts]") {
  Rng rng_double{20}, rng_float{20};
  const SupernetConfig config{.input_size = 4, .num_cells = 2, .cell = {.width = 3}};
  Supernet<double, 2> net_double(config);
  Supernet<float, 2> net_float(config);
  net_double.init(rng_double);
  net_float.init(rng_float);
  Rng data{21};
  const Matrix<double> x = random_matrix(4, 5, data);
  const Matrix<double> y_double = net_double.forward(x);
  const Matrix<float> y_float = net_float.forward(x.cast<float>());
  REQUIRE(y_float.cast<double>().isApprox(y_double, 1e-5));
  const Matrix<float> dx = net_float.backward(Matrix<float>::Ones(3, 5));
  REQUIRE(dx.allFinite());
  auto discrete = discretize_with_weights(net_float, 2);
  REQUIRE(discrete.forward(x.cast<float>()).allFinite());
}
