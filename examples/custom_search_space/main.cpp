// custom_search_space — bring your own search space.
//   custom_search_space --steps 100000 --out out/custom_search_space
// (1) RL-DARTS with a user-defined op: `Gate` (y = sigmoid(g) ⊙ x, a learnable per-feature gate)
//     satisfies nn::darts::Op, so it drops into a custom OpSet next to library ops; the op is
//     checked against finite differences, a supernet policy over that op set is trained with PPO
//     on Pendulum (α jointly with θ, α logged every iteration), and δ(α) is printed as text and
//     written as Graphviz dot.
// (2) HyperPPO with a user-defined MLP space: other widths and depths, filtered by size.
// Outputs in --out: alpha_weights.csv, train.csv, cell.txt, cell.dot.

#include <CLI/CLI.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <string_view>

#include "../common/help_format.hpp"
#include "../common/ppo_cli.hpp"
#include "nasrl/arch/search_space.hpp"
#include "nasrl/env/pendulum.hpp"
#include "nasrl/nn/darts/arch_log.hpp"
#include "nasrl/nn/darts/policy.hpp"
#include "nasrl/nn/gradient_check.hpp"
#include "nasrl/rl/ppo.hpp"

namespace fs = std::filesystem;
using namespace nasrl;
namespace darts = nasrl::nn::darts;

// A user-defined op: what nn::darts::Op asks for is a scalar type, a name, a width constructor,
// forward/backward on a width x batch matrix (results kept in the op), output(), width(), init
// and visit_params.
template <class S>
class Gate {
 public:
  using scalar_type = S;
  static constexpr std::string_view name = "gate";
  explicit Gate(Index width) : gate(width, 1) {
    core::require(width > 0, "Gate: width ", width, ", expected > 0");
  }
  [[nodiscard]] Index width() const { return gate.rows(); }
  void init(core::Rng&) { gate.value.setZero(); }  // every gate starts half open
  const Batch<S>& forward(const Batch<S>& x) {
    core::require(x.rows() == width(), "Gate::forward: input has ", x.rows(),
                  " rows, expected the width ", width());
    open_ = (S(1) + (-gate.value.col(0).array()).exp()).inverse();
    input_ = x;
    output_ = open_.matrix().asDiagonal() * x;
    return output_;
  }
  const Batch<S>& backward(const Batch<S>& dy) {
    core::require(dy.rows() == output_.rows() && dy.cols() == output_.cols(),
                  "Gate::backward: gradient is ", dy.rows(), "x", dy.cols(), ", expected ",
                  output_.rows(), "x", output_.cols());
    // d sigmoid(g) / dg = sigmoid(g) (1 - sigmoid(g)).
    gate.grad.col(0).array() +=
        (dy.array() * input_.array()).rowwise().sum() * open_ * (S(1) - open_);
    input_grad_ = open_.matrix().asDiagonal() * dy;
    return input_grad_;
  }
  [[nodiscard]] const Batch<S>& output() const { return output_; }
  template <class F>
  void visit_params(F&& f) {
    f(gate);
  }

  core::Param<S, Dynamic, 1> gate;

 private:
  Eigen::Array<S, Dynamic, 1> open_;
  Batch<S> input_, output_, input_grad_;
};
static_assert(darts::Op<Gate<double>>);

// The op set: Zero and Skip are required (a static_assert says so), the rest is the user's.
using MyOpSet = darts::OpSet<darts::ZeroOp, darts::SkipOp, Gate, darts::DenseTanhOp, darts::TanhOp>;
constexpr int nodes = 3;
using MyPolicy = darts::SupernetPolicy<float, nodes, MyOpSet>;

namespace {

// The op's backward against central differences, in double, as every library op is tested.
bool check_gate() {
  core::Rng rng{1};
  Gate<double> op(4);
  for (Index i = 0; i < 4; ++i) op.gate.value(i, 0) = rng.normal();
  Batch<double> x(4, 3), c(4, 3);
  for (Index k = 0; k < x.size(); ++k) x.data()[k] = rng.normal();
  for (Index k = 0; k < c.size(); ++k) c.data()[k] = rng.normal();
  auto loss = [&] { return (op.forward(x).array() * c.array()).sum(); };
  const auto params = nn::check_param_gradients(op, loss, [&] { op.backward(c); });
  op.forward(x);
  const Batch<double> dx = op.backward(c);
  const auto inputs = nn::check_input_gradient(x, dx, [&](const Batch<double>& probe) {
    return (op.forward(probe).array() * c.array()).sum();
  });
  std::cout << "gate op gradient check: parameters " << (params.passed(1e-6) ? "ok" : "FAILED")
            << ", input " << (inputs.passed(1e-6) ? "ok" : "FAILED") << "\n";
  return params.passed(1e-6) && inputs.passed(1e-6);
}

}  // namespace

int main(int argc, char** argv) {
  rl::PpoConfig config;  // the Pendulum settings of the library's learning tests
  config.num_envs = 16;
  config.rollout_steps = 128;
  config.env_threads = 1;
  config.epochs = 10;
  config.minibatches = 4;
  config.learning_rate = 1e-3;
  config.gamma = 0.95;
  config.value_clip = 0.0;
  long steps = 100'000;
  Index width = 8, keep = 2;
  std::string out_dir = "out/custom_search_space";
  CLI::App app{"A user-defined DARTS op and op set (and a user-defined HyperPPO space)."};
  nasrl_examples::use_help_format(app);
  app.add_option("--steps", steps, "PPO env steps of the supernet search on Pendulum")
      ->capture_default_str()
      ->group("Run");
  app.add_option("--width", width, "features per cell state")
      ->capture_default_str()
      ->group("DARTS");
  app.add_option("--keep", keep, "K, edges kept per node by δ(α)")
      ->capture_default_str()
      ->group("DARTS");
  app.add_option("--out", out_dir, "output folder")->capture_default_str()->group("Run");
  nasrl_examples::add_ppo_config_options(app, config);
  CLI11_PARSE(app, argc, argv);

  try {
    const fs::path out = out_dir;
    fs::create_directories(out);
    if (!check_gate()) return 1;

    std::cout << "\n(1) RL-DARTS over the op set {";
    for (std::size_t o = 0; o < MyOpSet::size; ++o)
      std::cout << (o ? ", " : "") << MyOpSet::names[o];
    std::cout << "}, " << nodes << " nodes per cell\n";
    core::Rng rng(config.seed);
    const darts::SupernetConfig net{
        .input_size = env::Pendulum::obs_dim, .num_cells = 1, .cell = {.width = width}};
    MyPolicy supernet =
        darts::make_supernet_policy<float, nodes, MyOpSet>(net, env::Pendulum::act_dim, rng);
    config.csv_log = (out / "train.csv").string();
    env::VecEnv<env::Pendulum> envs(config.num_envs, config.seed, config.env_threads);
    rl::Ppo<env::Pendulum, float, MyPolicy> trainer(config, std::move(supernet), envs, rng.split(1),
                                                    "supernet");
    darts::ArchWeightLog alpha_log(out / "alpha_weights.csv");
    trainer.train(steps, [&](const rl::IterationStats& stats) {
      alpha_log.write(stats.iteration, stats.env_steps, trainer.actor().policy(0));
    });
    const auto& trained = trainer.actor().policy(0);
    std::cout << "supernet: " << core::num_params(trainer.actor().policy(0))
              << " parameters, training return " << trainer.last_stats().mean_episode_return
              << "\nsoftmax(α) at the end:\n";
    for (const auto& weight : trained.arch_weights())
      std::cout << "  " << weight.column_name() << " " << weight.weight << "\n";

    core::Rng fresh = rng.split(2);
    auto cell = darts::discretize(trained, keep, fresh);
    std::cout << "\nδ(α) with K = " << keep << " (" << core::num_params(cell)
              << " parameters, fresh weights for retraining):\n"
              << cell.torso().to_string();
    std::ofstream(out / "cell.txt") << cell.torso().to_string();
    std::ofstream(out / "cell.dot") << cell.torso().to_dot("custom_cell");

    std::cout << "\n(2) HyperPPO over a user-defined MLP space: widths {8, 24, 48}, depth 1..3, "
                 "at most 2000 parameters on Pendulum\n";
    const auto space =
        arch::SearchSpace::mlp({8, 24, 48}, 3, 1, {.obs_dim = 3, .act_dim = 1})
            .filtered([](const arch::Architecture& a) { return a.num_params(3, 1) <= 2000; });
    std::cout << space.size() << " architectures, from " << space.at(0).to_string() << " ("
              << space.at(0).num_params(3, 1) << " parameters) to "
              << space.at(space.size() - 1).to_string() << " ("
              << space.at(space.size() - 1).num_params(3, 1)
              << "); pass it to rl::HyperPpo as the space.\n";
    std::cout << "\noutputs in " << out.string() << "\n";
  } catch (const std::exception& error) {
    std::cerr << "custom_search_space: " << error.what() << "\n";
    return 1;
  }
  return 0;
}
