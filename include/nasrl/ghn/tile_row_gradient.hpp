#pragma once
// The inner loop of the weight decoder's backward pass (ghn/weight_decoder.hpp). For one tile
// row, every layer that uses it adds its normalised row gradient x (one entry per tile column j)
// into the last Linear, weight_grad(:, j) += x_j * features and bias_grad(j) += x_j, and collects
// feature_grad += x_j * weights(:, j). Per output the sums run over the layers in the order given
// (the order WeightDecoder::apply_factored uses), however the loops are blocked, so the result
// is bitwise that of one layer after the other.

#include <algorithm>
#include <array>
#include <cstddef>
#include <span>

#include <Eigen/Core>

#include "nasrl/core/types.hpp"

namespace nasrl::ghn::detail {

template <class Scalar>
struct TileRowLayer {
  const Scalar* features;  // the layer's feature column (Features values)
  const Scalar* row;       // its normalised gradient of the tile row (cols values)
  Index cols;              // the tile columns it uses
  Scalar* feature_grad;    // its feature-gradient sum (Features values), updated
};

// Column j of the row: weights + j * Features (weight_grad likewise) and bias_grad[j].
template <class Scalar, int Features>
class TileRowGradient {
 public:
  // weight_grad == nullptr: feature gradients only (the decoder's own gradients are recorded
  // elsewhere, in factored form).
  static void accumulate(std::span<const TileRowLayer<Scalar>> layers, const Scalar* weights,
                         Scalar* weight_grad, Scalar* bias_grad) {
    if (weight_grad != nullptr)
      accumulate<true>(layers, weights, weight_grad, bias_grad);
    else
      accumulate<false>(layers, weights, weight_grad, bias_grad);
  }

 private:
  // Eigen's SIMD packet for Scalar, or Scalar itself where Features is not a multiple of its
  // width (std::conditional_t would drop the packet type's alignment attributes).
  using FullPacket = typename Eigen::internal::packet_traits<Scalar>::type;
  static constexpr int full_lanes = Eigen::internal::unpacket_traits<FullPacket>::size;
  static auto packet_type() {
    if constexpr (Features % full_lanes == 0)
      return FullPacket{};
    else
      return Scalar{};
  }
  using Packet = decltype(packet_type());
  static constexpr int lanes = Features % full_lanes == 0 ? full_lanes : 1;
  static constexpr std::size_t packets = Features / lanes;
  static constexpr int registers = EIGEN_ARCH_DEFAULT_NUMBER_OF_REGISTERS;
  // Few features: the features and sums of layers_per_pass layers stay in registers while the
  // columns of a chunk stream by (a column's weights and gradient are loaded once per pass).
  // Many (one layer's features, sums, weights and gradient would not fit): a column's gradient
  // stays in registers while every layer updates it, and the sums are read and written.
  static constexpr bool in_passes = 4 * packets + 1 <= registers;
  static constexpr std::size_t layers_per_pass =
      std::max<std::size_t>(1, registers / (4 * packets));
  // The chunk's weights and weight gradients (2 x 4096 values) stay in L1 between passes.
  static constexpr Index columns_per_chunk = std::max(8, 4096 / Features);

  template <bool WithWeights>
  static void accumulate(std::span<const TileRowLayer<Scalar>> layers, const Scalar* weights,
                         Scalar* weight_grad, Scalar* bias_grad) {
    Index width = 0;
    for (const auto& layer : layers) width = std::max(width, layer.cols);
    if constexpr (in_passes) {
      for (Index begin = 0; begin < width; begin += columns_per_chunk)
        for (std::size_t first = 0; first < layers.size(); first += layers_per_pass)
          pass<WithWeights>(layers.subspan(first, std::min(layers_per_pass, layers.size() - first)),
                            weights, weight_grad, bias_grad, begin,
                            std::min(width, begin + columns_per_chunk));
    } else {
      by_column<WithWeights>(layers, weights, weight_grad, bias_grad, width);
    }
  }

  // Columns [begin, end) for up to layers_per_pass layers. Every array is indexed by constants
  // after unrolling (loops over all slots, tests inside), which keeps them in registers.
  template <bool WithWeights>
  static void pass(std::span<const TileRowLayer<Scalar>> layers, const Scalar* weights,
                   Scalar* weight_grad, Scalar* bias_grad, Index begin, Index end) {
    namespace ei = Eigen::internal;
    Packet features[layers_per_pass][packets], sums[layers_per_pass][packets];
    std::array<const Scalar*, layers_per_pass> rows{};
    std::array<Index, layers_per_pass> cols{};  // 0 for the slots past layers.size()
    for (std::size_t b = 0; b < layers_per_pass; ++b) {
      const bool used = b < layers.size();
      for (std::size_t p = 0; p < packets; ++p) {
        features[b][p] =
            used ? ei::ploadu<Packet>(layers[b].features + p * lanes) : ei::pset1<Packet>(0);
        sums[b][p] =
            used ? ei::ploadu<Packet>(layers[b].feature_grad + p * lanes) : ei::pset1<Packet>(0);
      }
      rows[b] = used ? layers[b].row : nullptr;
      cols[b] = used ? layers[b].cols : 0;
    }
    end = std::min(end, *std::max_element(cols.begin(), cols.end()));
    for (Index j = begin; j < end; ++j) {
      Packet w[packets], g[packets];
      // (No offset from weight_grad when it is null.)
      Scalar* column_grad = WithWeights ? weight_grad + j * Features : nullptr;
      Scalar bias = load<WithWeights>(weights + j * Features, column_grad, bias_grad + j, w, g);
      for (std::size_t b = 0; b < layers_per_pass; ++b) {
        if (j >= cols[b]) continue;
        const Scalar x = rows[b][j];
        const Packet xs = ei::pset1<Packet>(x);
        for (std::size_t p = 0; p < packets; ++p) {
          if constexpr (WithWeights) g[p] = multiply_add(xs, features[b][p], g[p]);
          sums[b][p] = multiply_add(xs, w[p], sums[b][p]);
        }
        bias += x;
      }
      if constexpr (WithWeights) store(column_grad, g, bias_grad + j, bias);
    }
    for (std::size_t b = 0; b < layers_per_pass; ++b)
      for (std::size_t p = 0; p < packets; ++p)
        if (b < layers.size()) ei::pstoreu(layers[b].feature_grad + p * lanes, sums[b][p]);
  }

  template <bool WithWeights>
  static void by_column(std::span<const TileRowLayer<Scalar>> layers, const Scalar* weights,
                        Scalar* weight_grad, Scalar* bias_grad, Index width) {
    namespace ei = Eigen::internal;
    for (Index j = 0; j < width; ++j) {
      Packet w[packets], g[packets];
      // (No offset from weight_grad when it is null.)
      Scalar* column_grad = WithWeights ? weight_grad + j * Features : nullptr;
      Scalar bias = load<WithWeights>(weights + j * Features, column_grad, bias_grad + j, w, g);
      for (const auto& layer : layers) {
        if (j >= layer.cols) continue;
        const Scalar x = layer.row[j];
        const Packet xs = ei::pset1<Packet>(x);
        for (std::size_t p = 0; p < packets; ++p) {
          Scalar* sum = layer.feature_grad + p * lanes;
          if constexpr (WithWeights)
            g[p] = multiply_add(xs, ei::ploadu<Packet>(layer.features + p * lanes), g[p]);
          ei::pstoreu(sum, multiply_add(xs, w[p], ei::ploadu<Packet>(sum)));
        }
        bias += x;
      }
      if constexpr (WithWeights) store(column_grad, g, bias_grad + j, bias);
    }
  }

  // x * y + sum as a product and a sum, not Eigen's pmadd (an explicit FMA where the target has
  // one): the compiler contracts them exactly where it contracts the rest of the library's
  // products, WeightDecoder::apply_factored's included, so both stay bitwise equal in any build.
  static Packet multiply_add(const Packet& x, const Packet& y, const Packet& sum) {
    return Eigen::internal::padd(Eigen::internal::pmul(x, y), sum);
  }
  // A column's weights, and (WithWeights) its weight gradient; returns its bias gradient.
  template <bool WithWeights>
  static Scalar load(const Scalar* weights, const Scalar* weight_grad, const Scalar* bias_grad,
                     Packet (&w)[packets], Packet (&g)[packets]) {
    for (std::size_t p = 0; p < packets; ++p) {
      w[p] = Eigen::internal::ploadu<Packet>(weights + p * lanes);
      if constexpr (WithWeights) g[p] = Eigen::internal::ploadu<Packet>(weight_grad + p * lanes);
    }
    return WithWeights ? *bias_grad : Scalar(0);
  }
  static void store(Scalar* weight_grad, const Packet (&g)[packets], Scalar* bias_grad,
                    Scalar bias) {
    for (std::size_t p = 0; p < packets; ++p)
      Eigen::internal::pstoreu(weight_grad + p * lanes, g[p]);
    *bias_grad = bias;
  }
};

}  // namespace nasrl::ghn::detail
