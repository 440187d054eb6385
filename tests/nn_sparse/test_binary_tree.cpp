#include <algorithm>
#include <catch2/catch.hpp>
#include <iostream>
#include <nasrl/core/param.hpp>
#include <nasrl/nn/mlp.hpp>
#include <nasrl/nn/sparse/connectivity.hpp>
#include <nasrl/nn/sparse/tree_mlp.hpp>
#include <set>

using namespace nasrl;
using nn::sparse::Connectivity;

namespace {
// The network inputs each unit of layer `depth` depends on.
std::vector<std::set<Index>> receptive_fields(const std::vector<Connectivity>& layers,
                                              std::size_t depth) {
  std::vector<std::set<Index>> fields;
  for (const auto& unit : layers[0].unit_inputs) fields.emplace_back(unit.begin(), unit.end());
  for (std::size_t l = 1; l <= depth; ++l) {
    std::vector<std::set<Index>> next;
    for (const auto& unit : layers[l].unit_inputs) {
      std::set<Index> field;
      for (const Index source : unit)
        field.insert(fields[static_cast<std::size_t>(source)].begin(),
                     fields[static_cast<std::size_t>(source)].end());
      next.push_back(field);
    }
    fields = next;
  }
  return fields;
}

// The units a layer combines see pairwise disjoint input sets.
bool combines_disjoint_sets(const std::vector<Connectivity>& layers, std::size_t l) {
  const auto below = receptive_fields(layers, l - 1);
  for (const auto& unit : layers[l].unit_inputs) {
    std::size_t total = 0;
    std::set<Index> all;
    for (const Index source : unit) {
      total += below[static_cast<std::size_t>(source)].size();
      all.insert(below[static_cast<std::size_t>(source)].begin(),
                 below[static_cast<std::size_t>(source)].end());
    }
    if (all.size() != total) return false;
  }
  return true;
}
}  // namespace

TEST_CASE("the seed's binary tree: 7 pairs x 10 units, unit i combines i and i + 10",
          "[nn_sparse][tree]") {
  const auto tree = nn::sparse::binary_tree(14, {2, 2, 2}, 10);
  REQUIRE(tree.size() == 3);
  for (const auto& layer : tree) REQUIRE(layer.outputs() == 70);
  REQUIRE(tree[0].inputs == 14);
  for (Index u = 0; u < 70; ++u) {
    const Index pair = u / 10;
    REQUIRE(tree[0].unit_inputs[static_cast<std::size_t>(u)] ==
            std::vector<Index>{2 * pair, 2 * pair + 1});
    std::vector<Index> expected{u, (u + 10) % 70};
    std::sort(expected.begin(), expected.end());
    REQUIRE(tree[1].unit_inputs[static_cast<std::size_t>(u)] == expected);
  }
  REQUIRE(combines_disjoint_sets(tree, 1));
  REQUIRE(combines_disjoint_sets(tree, 2));
  for (const auto& field : receptive_fields(tree, 1)) REQUIRE(field.size() == 4);
  for (const auto& field : receptive_fields(tree, 2)) REQUIRE(field.size() == 8);
  // every input reaches the first layer
  std::set<Index> seen;
  for (const auto& unit : tree[0].unit_inputs) seen.insert(unit.begin(), unit.end());
  REQUIRE(seen.size() == 14);
  // a mask row holds exactly the unit's tuple
  const Matrix<double> mask = tree[1].mask<double>();
  REQUIRE(mask.rowwise().sum().minCoeff() == 2.0);
  REQUIRE(mask.rowwise().sum().maxCoeff() == 2.0);
  REQUIRE(mask(3, 3) == 1.0);
  REQUIRE(mask(3, 13) == 1.0);
}

TEST_CASE("the 4-then-3 variant combines up to 12 inputs", "[nn_sparse][tree]") {
  const auto tree = nn::sparse::binary_tree(14, {4, 3}, 17);
  REQUIRE(tree.size() == 2);
  REQUIRE(tree[0].outputs() == 68);  // 4 tuples (the last of 2 inputs) x 17 units
  REQUIRE(tree[0].unit_inputs.back() == std::vector<Index>{12, 13});
  REQUIRE(tree[0].unit_inputs.front() == std::vector<Index>{0, 1, 2, 3});
  for (const auto& unit : tree[1].unit_inputs) REQUIRE(unit.size() == 3);
  REQUIRE(combines_disjoint_sets(tree, 1));
  std::size_t largest = 0;
  for (const auto& field : receptive_fields(tree, 1)) largest = std::max(largest, field.size());
  REQUIRE(largest == 12);
}

TEST_CASE("binary_tree is generic and refuses trees that would repeat inputs",
          "[nn_sparse][tree]") {
  const auto tree = nn::sparse::binary_tree(9, {3, 3}, 2);
  REQUIRE(tree[0].outputs() == 6);
  REQUIRE(combines_disjoint_sets(tree, 1));
  for (const auto& field : receptive_fields(tree, 1)) REQUIRE(field.size() == 9);
  REQUIRE_THROWS_WITH(nn::sparse::binary_tree(14, {2, 2, 2, 2}, 10),
                      Catch::Contains("would combine 8 of the 7 first-layer tuples"));
  REQUIRE_THROWS_WITH(nn::sparse::binary_tree(14, {}, 10), Catch::Contains("no tuple sizes"));
  REQUIRE_THROWS_WITH(nn::sparse::binary_tree(14, {2, 0}, 10),
                      Catch::Contains("tuple size of layer 1 is 0"));
  REQUIRE_THROWS_WITH(nn::sparse::binary_tree(3, {4}, 1), Catch::Contains("exceeds the 3"));
}

TEST_CASE("parameter counts of the tree policies next to the dense 14-64-64-4 MLP",
          "[nn_sparse][tree]") {
  nn::Mlp<float, nn::Tanh, 14, 64, 64, 4> dense;
  Index dense_weights = 0;
  dense.visit_params([&](auto& param) {
    if (param.cols() > 1) dense_weights += param.size();
  });
  REQUIRE(dense_weights == 5248);  // the seed's 14*64 + 64*64 + 64*4, biases not counted
  REQUIRE(core::num_params(dense) == 5248 + 64 + 64 + 4);

  nn::sparse::TreeMlp<float> binary(nn::sparse::binary_tree(14, {2, 2, 2}, 10), 4);
  REQUIRE(binary.connections() == 3 * 70 * 2 + 70 * 4);  // 700
  // the compact store holds exactly those plus biases: 914; the masked one stores full matrices
  nn::sparse::TreeMlp<float, nn::Tanh, nn::sparse::GatheredDense<float, nn::Tanh>> compact(
      nn::sparse::binary_tree(14, {2, 2, 2}, 10), 4);
  REQUIRE(compact.connections() == 700);
  REQUIRE(core::num_params(compact) == 700 + 3 * 70 + 4);
  REQUIRE(core::num_params(binary) == 70 * 14 + 2 * 70 * 70 + 70 * 4 + 3 * 70 + 4);
  nn::sparse::TreeMlp<float> four_three(nn::sparse::binary_tree(14, {4, 3}, 17), 4);
  REQUIRE(four_three.connections() == (17 * 3 * 4 + 17 * 2) + 68 * 3 + 68 * 4);
  std::cout << "weights (biases not counted): dense 14-64-64-4 " << dense_weights
            << ", binary tree (2,2,2)x10 " << binary.connections() << " ("
            << 100.0 * static_cast<double>(binary.connections()) / 5248.0 << " %), tree (4,3)x17 "
            << four_three.connections() << " ("
            << 100.0 * static_cast<double>(four_three.connections()) / 5248.0 << " %)\n";
}
