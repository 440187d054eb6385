#pragma once
// Connectivity of an explicitly sparse layer (which inputs each unit sees) and the binary-tree
// builder of seed 003 §3.3.2.
//
// binary_tree(inputs, tuple_sizes, units_per_tuple) lays out one layer per tuple size:
// - first layer: the inputs are cut into consecutive tuples of tuple_sizes[0] (the last tuple
//   takes what is left when the size does not divide the input count), each tuple is seen by
//   units_per_tuple units; unit u sees tuple u / units_per_tuple;
// - layer l >= 1: unit i combines the previous layer's units i + r * stride (r < tuple_sizes[l],
//   modulo the width) with stride = units_per_tuple * (product of tuple_sizes[1..l-1]). A unit of
//   layer l then covers product(tuple_sizes[1..l]) consecutive first-layer tuples, so the units it
//   combines see disjoint input sets as long as that product is at most the tuple count.
// The seed's tree: binary_tree(14, {2, 2, 2}, 10) = 7 pairs x 10 = 70 units per layer, unit i of
// the second layer combines units i and i + 10 (a unit of the third layer sees 8 inputs); the
// variant binary_tree(14, {4, 3}, copies) combines 4 and then 3 (up to 12 inputs).

#include <algorithm>
#include <cstddef>
#include <utility>
#include <vector>

#include "nasrl/core/error.hpp"
#include "nasrl/core/types.hpp"

namespace nasrl::nn::sparse {

struct Connectivity {
  Index inputs = 0;
  std::vector<std::vector<Index>> unit_inputs;  // unit j reads inputs unit_inputs[j], ascending

  [[nodiscard]] Index outputs() const { return static_cast<Index>(unit_inputs.size()); }
  [[nodiscard]] Index connections() const {
    Index count = 0;
    for (const auto& unit : unit_inputs) count += static_cast<Index>(unit.size());
    return count;
  }

  // outputs x inputs, 1 where a connection exists.
  template <class Scalar>
  [[nodiscard]] Matrix<Scalar> mask() const {
    Matrix<Scalar> result = Matrix<Scalar>::Zero(outputs(), inputs);
    for (Index j = 0; j < outputs(); ++j)
      for (const Index i : unit_inputs[static_cast<std::size_t>(j)]) result(j, i) = Scalar(1);
    return result;
  }
};

// Checks that every unit reads at least one input, each in range and at most once.
inline void validate(const Connectivity& connectivity) {
  core::require(connectivity.inputs > 0 && connectivity.outputs() > 0,
                "Connectivity: ", connectivity.outputs(), " units over ", connectivity.inputs,
                " inputs, expected positive sizes");
  for (Index j = 0; j < connectivity.outputs(); ++j) {
    const auto& unit = connectivity.unit_inputs[static_cast<std::size_t>(j)];
    core::require(!unit.empty(), "Connectivity: unit ", j, " reads no input, expected >= 1");
    for (std::size_t k = 0; k < unit.size(); ++k) {
      core::require(unit[k] >= 0 && unit[k] < connectivity.inputs, "Connectivity: unit ", j,
                    " reads input ", unit[k], ", expected 0 <= input < ", connectivity.inputs);
      core::require(k == 0 || unit[k] > unit[k - 1], "Connectivity: unit ", j, " lists input ",
                    unit[k], " after ", unit[k == 0 ? 0 : k - 1],
                    ", expected strictly ascending inputs");
    }
  }
}

inline std::vector<Connectivity> binary_tree(Index inputs, const std::vector<Index>& tuple_sizes,
                                             Index units_per_tuple) {
  core::require(inputs > 0, "binary_tree: inputs = ", inputs, ", expected >= 1");
  core::require(!tuple_sizes.empty(), "binary_tree: no tuple sizes, expected one per layer");
  core::require(units_per_tuple > 0, "binary_tree: units_per_tuple = ", units_per_tuple,
                ", expected >= 1");
  for (std::size_t l = 0; l < tuple_sizes.size(); ++l)
    core::require(tuple_sizes[l] >= 1, "binary_tree: tuple size of layer ", l, " is ",
                  tuple_sizes[l], ", expected >= 1");
  const Index first = tuple_sizes[0];
  core::require(first <= inputs, "binary_tree: first tuple size ", first, " exceeds the ", inputs,
                " inputs");
  const Index tuples = (inputs + first - 1) / first;
  const Index width = tuples * units_per_tuple;

  std::vector<Connectivity> layers;
  Connectivity input_layer{inputs, {}};
  for (Index u = 0; u < width; ++u) {
    const Index begin = (u / units_per_tuple) * first;
    std::vector<Index> unit;
    for (Index i = begin; i < std::min(begin + first, inputs); ++i) unit.push_back(i);
    input_layer.unit_inputs.push_back(std::move(unit));
  }
  layers.push_back(std::move(input_layer));

  Index stride = units_per_tuple;
  Index covered = 1;  // first-layer tuples covered by one unit of the layer being built
  for (std::size_t l = 1; l < tuple_sizes.size(); ++l) {
    covered *= tuple_sizes[l];
    core::require(covered <= tuples, "binary_tree: layer ", l, " would combine ", covered,
                  " of the ", tuples, " first-layer tuples, expected at most ", tuples,
                  " (more would repeat inputs)");
    Connectivity layer{width, {}};
    for (Index i = 0; i < width; ++i) {
      std::vector<Index> unit;
      for (Index r = 0; r < tuple_sizes[l]; ++r) unit.push_back((i + r * stride) % width);
      std::sort(unit.begin(), unit.end());
      layer.unit_inputs.push_back(std::move(unit));
    }
    layers.push_back(std::move(layer));
    stride *= tuple_sizes[l];
  }
  return layers;
}

}  // namespace nasrl::nn::sparse
