// The weight decoder's tile-row gradient pass against plain loops, for widths that take each of
// its code paths (packets held across columns, a column held across layers, plain scalars).

#include <algorithm>
#include <catch2/catch.hpp>
#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include "nasrl/core/rng.hpp"
#include "nasrl/ghn/tile_row_gradient.hpp"

namespace {

using nasrl::Index;
using nasrl::core::Rng;
using nasrl::ghn::detail::TileRowGradient;
using nasrl::ghn::detail::TileRowLayer;

// A tile row of `columns` decoder columns and layers of the given widths, with random values.
template <class Scalar, int Features>
struct RowCase {
  std::vector<Index> widths;
  Index columns;
  std::vector<Scalar> weights, weight_grad, bias_grad;
  std::vector<std::vector<Scalar>> features, rows, feature_grad;

  RowCase(std::vector<Index> layer_widths, std::uint64_t seed)
      : widths(std::move(layer_widths)), columns(0) {
    Rng rng{seed};
    auto random = [&](std::size_t n) {
      std::vector<Scalar> values(n);
      for (auto& v : values) v = static_cast<Scalar>(rng.normal());
      return values;
    };
    for (Index w : widths) columns = std::max(columns, w);
    const auto cells = static_cast<std::size_t>(columns * Features);
    weights = random(cells);
    weight_grad = random(cells);
    bias_grad = random(static_cast<std::size_t>(columns));
    for (Index w : widths) {
      features.push_back(random(Features));
      rows.push_back(random(static_cast<std::size_t>(w)));
      feature_grad.push_back(random(Features));
    }
  }

  std::vector<TileRowLayer<Scalar>> layers(std::size_t first, std::size_t last) {
    std::vector<TileRowLayer<Scalar>> out;
    for (std::size_t k = first; k < last; ++k)
      out.push_back({features[k].data(), rows[k].data(), widths[k], feature_grad[k].data()});
    return out;
  }

  // The sums in double, one layer after the other.
  void reference(bool with_weights, std::vector<double>& wg, std::vector<double>& bg,
                 std::vector<std::vector<double>>& fg) const {
    wg.assign(weight_grad.begin(), weight_grad.end());
    bg.assign(bias_grad.begin(), bias_grad.end());
    fg.clear();
    for (std::size_t k = 0; k < widths.size(); ++k) {
      fg.emplace_back(feature_grad[k].begin(), feature_grad[k].end());
      for (Index j = 0; j < widths[k]; ++j) {
        const double x = rows[k][static_cast<std::size_t>(j)];
        for (int i = 0; i < Features; ++i) {
          const auto at = static_cast<std::size_t>(j * Features + i);
          fg[k][static_cast<std::size_t>(i)] += x * weights[at];
          if (with_weights) wg[at] += x * features[k][static_cast<std::size_t>(i)];
        }
        if (with_weights) bg[static_cast<std::size_t>(j)] += x;
      }
    }
  }
};

template <class Scalar, int Features>
void check_against_plain_loops(double tolerance) {
  // More layers than one pass holds, ragged widths, one wider than a column chunk at 32 features.
  RowCase<Scalar, Features> row({7, 256, 3, 64, 130, 1, 256, 17, 40}, 5);
  for (bool with_weights : {true, false}) {
    INFO("with weights: " << with_weights);
    RowCase<Scalar, Features> run = row;
    std::vector<double> wg, bg;
    std::vector<std::vector<double>> fg;
    run.reference(with_weights, wg, bg, fg);
    const auto layers = run.layers(0, run.widths.size());
    TileRowGradient<Scalar, Features>::accumulate(layers, run.weights.data(),
                                                  with_weights ? run.weight_grad.data() : nullptr,
                                                  run.bias_grad.data());
    for (std::size_t i = 0; i < wg.size(); ++i)
      REQUIRE(run.weight_grad[i] == Approx(wg[i]).margin(tolerance));
    for (std::size_t j = 0; j < bg.size(); ++j)
      REQUIRE(run.bias_grad[j] == Approx(bg[j]).margin(tolerance));
    for (std::size_t k = 0; k < fg.size(); ++k)
      for (std::size_t i = 0; i < fg[k].size(); ++i)
        REQUIRE(run.feature_grad[k][i] == Approx(fg[k][i]).margin(tolerance));
  }
}

// Sums run over the layers in the order given, so two calls over the two halves of the layer
// list give bitwise the result of one (WeightDecoder::apply_factored relies on that order).
template <class Scalar, int Features>
void check_split_is_bitwise_equal() {
  RowCase<Scalar, Features> whole({9, 256, 31, 200, 5, 128, 77}, 11);
  RowCase<Scalar, Features> split = whole;
  TileRowGradient<Scalar, Features>::accumulate(whole.layers(0, 7), whole.weights.data(),
                                                whole.weight_grad.data(), whole.bias_grad.data());
  for (auto [first, last] : {std::pair<std::size_t, std::size_t>{0, 3}, {3, 7}})
    TileRowGradient<Scalar, Features>::accumulate(split.layers(first, last), split.weights.data(),
                                                  split.weight_grad.data(), split.bias_grad.data());
  CHECK(split.weight_grad == whole.weight_grad);
  CHECK(split.bias_grad == whole.bias_grad);
  CHECK(split.feature_grad == whole.feature_grad);
}

}  // namespace

TEST_CASE("tile-row gradient pass equals plain loops over layers and columns", "[ghn]") {
  SECTION("32 float features (layers held in registers)") {
    check_against_plain_loops<float, 32>(1e-4);
  }
  SECTION("128 float features (a column held in registers)") {
    check_against_plain_loops<float, 128>(1e-3);
  }
  SECTION("5 double features (scalar lanes)") {
    check_against_plain_loops<double, 5>(1e-12);
  }
}

TEST_CASE("tile-row gradient pass over split layer lists is bitwise the pass over all", "[ghn]") {
  check_split_is_bitwise_equal<float, 32>();
  check_split_is_bitwise_equal<float, 128>();
  check_split_is_bitwise_equal<double, 5>();
}
