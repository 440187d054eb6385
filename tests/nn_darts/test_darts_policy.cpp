#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <nasrl/nn/darts/arch_log.hpp>
#include <nasrl/nn/darts/policy.hpp>
#include <nasrl/nn/darts/random_search.hpp>
#include <set>
#include <sstream>
#include <string>

#include "../support/layer_gradient_check.hpp"

using namespace nasrl;
using namespace nasrl::nn::darts;
using nasrl::core::Rng;

namespace {
template <class Model>
void randomize_alpha(Model& model, Rng& rng) {
  model.visit_arch_params([&](auto& alpha) {
    for (Index k = 0; k < alpha.size(); ++k) alpha.value.data()[k] = rng.normal();
  });
}
}  // namespace

TEST_CASE("a supernet policy is a Layer and passes the gradient check with α", "[nn_darts][grad]") {
  STATIC_REQUIRE(nn::Layer<SupernetPolicy<double, 2>>);
  STATIC_REQUIRE(nn::Layer<DiscretePolicy<double>>);
  Rng rng{1};
  auto policy = make_supernet_policy<double, 2>(
      {.input_size = 5, .num_cells = 2, .cell = {.width = 3, .num_inputs = 2}}, 2, rng);
  // A head of gain 0.01 would leave the torso's gradients near the finite-difference noise.
  policy.init_head(rng, 1.0);
  randomize_alpha(policy, rng);
  check_model(policy, 5, 2, 3, 2);
}

TEST_CASE("a discretised policy has fresh weights, fewer parameters and the action size",
          "[nn_darts]") {
  Rng rng{3};
  auto policy = make_supernet_policy<double, 3>(
      {.input_size = 4, .num_cells = 1, .cell = {.width = 6}}, 2, rng);
  randomize_alpha(policy, rng);
  auto discrete = discretize(policy, 2, rng);
  REQUIRE(discrete.output_size() == 2);
  REQUIRE(discrete.input_size() == 4);
  REQUIRE(core::num_params(discrete) < core::num_params(policy));
  REQUIRE(discrete.torso().cell(0).to_string() ==
          discretize(policy.torso().cell(0), 2, rng).to_string());
  Rng again{3};
  auto same_policy = make_supernet_policy<double, 3>(
      {.input_size = 4, .num_cells = 1, .cell = {.width = 6}}, 2, again);
  REQUIRE(same_policy.head().weight.value == policy.head().weight.value);
  check_model(discrete, 4, 2, 3, 5);
}

TEST_CASE("set_arch_learning_rate_scale sets α's scale and leaves θ at 1", "[nn_darts]") {
  Rng rng{6};
  auto policy = make_supernet_policy<float, 2>(
      {.input_size = 3, .num_cells = 2, .cell = {.width = 4}}, 1, rng);
  set_arch_learning_rate_scale(policy, 0.25);
  std::set<const void*> arch;
  policy.visit_arch_params([&](auto& p) {
    arch.insert(&p);
    REQUIRE(p.learning_rate_scale == 0.25);
  });
  REQUIRE(arch.size() == 2 * 3);
  Index weights = 0;
  policy.visit_weight_params([&](auto& p) {
    ++weights;
    REQUIRE(arch.count(&p) == 0);
    REQUIRE(p.learning_rate_scale == 1.0);
  });
  Index all = 0;
  policy.visit_params([&](auto&) { ++all; });
  REQUIRE(all == weights + Index(arch.size()));
  REQUIRE_THROWS_WITH(set_arch_learning_rate_scale(policy, -1.0),
                      Catch::Contains("scale -1, expected a finite value >= 0"));
}

TEST_CASE("random cells keep K distinct earlier sources per node and never Zero", "[nn_darts]") {
  using Set = DefaultOpSet;
  Rng rng{7};
  std::set<std::size_t> ops_seen;
  std::set<std::pair<Index, Index>> edges_seen;  // (node, from)
  for (int draw = 0; draw < 200; ++draw) {
    const auto nodes = random_edges<Set>(2, 4, 2, rng);
    REQUIRE(nodes.size() == 4);
    for (std::size_t node = 0; node < nodes.size(); ++node) {
      REQUIRE(nodes[node].size() == 2);
      REQUIRE(nodes[node][0].from < nodes[node][1].from);
      for (const auto& edge : nodes[node]) {
        REQUIRE(edge.from >= 0);
        REQUIRE(edge.from < 2 + Index(node));
        REQUIRE(edge.op != Set::zero_index);
        REQUIRE(edge.op < Set::size);
        ops_seen.insert(edge.op);
        edges_seen.insert({Index(node), edge.from});
      }
    }
  }
  REQUIRE(ops_seen.size() == Set::size - 1);
  REQUIRE(edges_seen.size() == 2 + 3 + 4 + 5);  // every possible edge was drawn
  // A node with fewer predecessors than K keeps all of them.
  const auto one_input = random_edges<Set>(1, 2, 3, rng);
  REQUIRE(one_input[0].size() == 1);
  REQUIRE(one_input[1].size() == 2);
  REQUIRE_THROWS_WITH(random_edges<Set>(1, 2, 0, rng), Catch::Contains("K = 0"));
}

TEST_CASE("random discrete policies are reproducible from the seed and trainable", "[nn_darts]") {
  const SupernetConfig config{.input_size = 3, .num_cells = 2, .cell = {.width = 4}};
  Rng a{8}, b{8}, c{9};
  auto first = random_discrete_policy<double, DefaultOpSet>(config, 3, 2, 2, a);
  auto second = random_discrete_policy<double, DefaultOpSet>(config, 3, 2, 2, b);
  auto other = random_discrete_policy<double, DefaultOpSet>(config, 3, 2, 2, c);
  REQUIRE(first.torso().to_string() == second.torso().to_string());
  REQUIRE(first.head().weight.value == second.head().weight.value);
  REQUIRE(first.torso().to_string() != other.torso().to_string());
  first.init_head(a, 1.0);
  check_model(first, 3, 2, 3, 10);
}

TEST_CASE("a resumed ArchWeightLog keeps the rows up to its checkpoint and appends after them",
          "[nn_darts]") {
  const auto path =
      std::filesystem::temp_directory_path() / "nasrl_test_arch_weight_log_resume.csv";
  Rng rng{11};
  auto policy = make_supernet_policy<double, 2>(
      {.input_size = 3, .num_cells = 1, .cell = {.width = 2}}, 1, rng);
  const auto lines = [&] {
    std::ifstream in(path);
    std::vector<std::string> firsts;
    for (std::string line; std::getline(in, line);)
      firsts.push_back(line.substr(0, line.find(',')));
    return firsts;
  };
  {
    ArchWeightLog log(path);
    for (long iteration = 0; iteration <= 3; ++iteration) log.write(iteration, 0, policy);
  }
  std::ofstream(path, std::ios::app) << "4,0.1";  // a row torn by a kill
  {
    ArchWeightLog resumed(path, 2);  // the checkpoint holds iteration 2
    CHECK(lines() == std::vector<std::string>{"iteration", "0", "1", "2"});
    resumed.write(3, 0, policy);
    // The header of the earlier sitting counts: a row of other weights is refused.
    REQUIRE_THROWS_WITH(resumed.write(4, 0, std::vector<ArchWeight>(2)),
                        Catch::Contains("2 weights, expected the 21 columns"));
  }
  CHECK(lines() == std::vector<std::string>{"iteration", "0", "1", "2", "3"});
  std::ofstream(path, std::ios::trunc) << "iteration,env_steps,c0";  // a header torn by a kill
  {
    ArchWeightLog restarted(path, 2);
    restarted.write(3, 0, policy);
  }
  CHECK(lines() == std::vector<std::string>{"iteration", "3"});
  std::filesystem::remove(path);
}

TEST_CASE("ArchWeightLog writes one row of softmax weights per call", "[nn_darts]") {
  const auto path = std::filesystem::temp_directory_path() / "nasrl_test_arch_weight_log.csv";
  Rng rng{11};
  auto policy = make_supernet_policy<double, 2>(
      {.input_size = 3, .num_cells = 1, .cell = {.width = 2}}, 1, rng);
  {
    ArchWeightLog log(path);
    log.write(1, 100, policy);
    policy.torso().cell(0).edge(1, 1).alpha.value(2, 0) = 3.0;
    log.write(2, 200, policy);
    REQUIRE_THROWS_WITH(log.write(3, 300, std::vector<ArchWeight>(2)),
                        Catch::Contains("2 weights, expected the 21 columns"));
  }
  std::ifstream in(path);
  std::string header, row1, row2;
  std::getline(in, header);
  std::getline(in, row1);
  std::getline(in, row2);
  REQUIRE(header.rfind("iteration,env_steps,c0_n0_from0_zero,c0_n0_from0_skip,", 0) == 0);
  REQUIRE(header.find("c0_n1_from1_dense_relu") != std::string::npos);
  auto fields = [](const std::string& line) {
    std::vector<double> values;
    std::stringstream stream(line);
    for (std::string item; std::getline(stream, item, ',');) values.push_back(std::stod(item));
    return values;
  };
  const auto first = fields(row1), second = fields(row2);
  REQUIRE(first.size() == 2 + 3 * 7);
  REQUIRE(first[0] == 1);
  REQUIRE(first[1] == 100);
  REQUIRE(first[2] == Approx(1.0 / 7));  // α starts at zero: uniform
  // Edge 2 (node 1 from 1), op 2 (dense_relu) now dominates that edge only.
  REQUIRE(second[2 + 2 * 7 + 2] == Approx(policy.torso().cell(0).edge(1, 1).weights()(2)));
  REQUIRE(second[2 + 2 * 7 + 2] > 0.7);
  REQUIRE(second[2 + 7] == Approx(1.0 / 7));
  std::filesystem::remove(path);
}

TEST_CASE("discrete_policy rebuilds a structure with fresh weights", "[nn_darts]") {
  const SupernetConfig config{.input_size = 3, .num_cells = 2, .cell = {.width = 4}};
  Rng rng{12};
  const auto edges = random_network_edges<DefaultOpSet>(config, 3, 2, rng);
  REQUIRE(edges.size() == 2);
  auto first = discrete_policy<double, DefaultOpSet>(config, edges, 2, rng);
  auto second = discrete_policy<double, DefaultOpSet>(config, edges, 2, rng);
  REQUIRE(first.torso().to_string() == second.torso().to_string());
  REQUIRE(first.head().weight.value != second.head().weight.value);
  REQUIRE(first.torso().projection().weight.value != second.torso().projection().weight.value);
  REQUIRE_THROWS_WITH((discrete_policy<double, DefaultOpSet>(
                          config, NetworkEdges(edges.begin(), edges.begin() + 1), 2, rng)),
                      Catch::Contains("1 cells of edges, expected num_cells = 2"));
}
