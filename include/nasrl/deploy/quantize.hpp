#pragma once
// Weight-only int8 quantisation for export_c_header. Row r of a layer (its weights and its bias,
// the weight of a constant input 1) is stored as int8 in steps of step_r = unit * row_scale[r]:
// one float `unit` per layer and one uint8 `row_scale` per row, chosen so that the row's largest
// entry is about 127 steps. The firmware computes step_r * (b_q + sum_j w_q[j] * x[j]) in float:
// the Cortex-M4F has a single-precision FPU, and what int8 saves here is flash, not time. Per-row
// steps keep the rows with small weights (e.g. an output layer next to a wide hidden one) as
// precise as the largest; a uint8 factor instead of a float per row keeps a 4-neuron policy under
// 30 % of its float bytes.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "nasrl/core/error.hpp"
#include "nasrl/core/types.hpp"

namespace nasrl::deploy {

struct QuantizedLayer {
  Index rows = 0;
  Index cols = 0;
  float unit = 1.0f;                    // step_r = unit * row_scale[r]
  std::vector<std::uint8_t> row_scale;  // rows entries, 1..255
  std::vector<std::int8_t> weight;      // row-major: weight[r * cols + c]
  std::vector<std::int8_t> bias;

  // Flash taken by the layer: int8 weights and biases, uint8 row scales, the float unit.
  [[nodiscard]] std::size_t bytes() const {
    return weight.size() + bias.size() + row_scale.size() + sizeof(float);
  }
  [[nodiscard]] float step(Index row) const {
    return unit * static_cast<float>(row_scale[static_cast<std::size_t>(row)]);
  }
  [[nodiscard]] Matrix<float> dequantized_weight() const {
    Matrix<float> w(rows, cols);
    for (Index r = 0; r < rows; ++r)
      for (Index c = 0; c < cols; ++c)
        w(r, c) = step(r) * static_cast<float>(weight[static_cast<std::size_t>(r * cols + c)]);
    return w;
  }
  [[nodiscard]] Vector<float> dequantized_bias() const {
    Vector<float> b(rows);
    for (Index r = 0; r < rows; ++r)
      b[r] = step(r) * static_cast<float>(bias[static_cast<std::size_t>(r)]);
    return b;
  }
};

// Quantises one dense layer (weight rows x cols, bias rows x 1); every entry ends up within half
// a step of its value.
template <class WeightDerived, class BiasDerived>
QuantizedLayer quantize_layer(const Eigen::MatrixBase<WeightDerived>& weight,
                              const Eigen::MatrixBase<BiasDerived>& bias) {
  core::require(bias.size() == weight.rows(), "quantize_layer: bias of size ", bias.size(),
                ", expected the weight's ", weight.rows(), " rows");
  core::require(weight.allFinite() && bias.allFinite(),
                "quantize_layer: a weight or bias is not finite, expected finite values");
  QuantizedLayer layer;
  layer.rows = weight.rows();
  layer.cols = weight.cols();
  Vector<double> row_max(layer.rows);
  for (Index r = 0; r < layer.rows; ++r)
    row_max[r] = std::max(weight.row(r).template cast<double>().cwiseAbs().maxCoeff(),
                          std::abs(static_cast<double>(bias(r))));
  const double largest = layer.rows > 0 ? row_max.maxCoeff() : 0.0;
  // A unit below float's normal range (a layer of weights under ~1e-34) would divide by zero or
  // lose its digits: such a layer is stored as zeros in steps of the default unit.
  const float unit = static_cast<float>(largest / 127.0 / 255.0);
  if (unit >= std::numeric_limits<float>::min()) layer.unit = unit;
  layer.row_scale.resize(static_cast<std::size_t>(layer.rows));
  layer.weight.resize(static_cast<std::size_t>(layer.rows * layer.cols));
  layer.bias.resize(static_cast<std::size_t>(layer.rows));
  for (Index r = 0; r < layer.rows; ++r) {
    const double wanted = std::ceil(row_max[r] / 127.0 / static_cast<double>(layer.unit));
    layer.row_scale[static_cast<std::size_t>(r)] =
        static_cast<std::uint8_t>(std::clamp(wanted, 1.0, 255.0));
    const double step = static_cast<double>(layer.step(r));
    const auto quantized = [&](double value) {
      return static_cast<std::int8_t>(std::clamp(std::nearbyint(value / step), -127.0, 127.0));
    };
    for (Index c = 0; c < layer.cols; ++c)
      layer.weight[static_cast<std::size_t>(r * layer.cols + c)] =
          quantized(static_cast<double>(weight(r, c)));
    layer.bias[static_cast<std::size_t>(r)] = quantized(static_cast<double>(bias(r)));
  }
  return layer;
}

}  // namespace nasrl::deploy
