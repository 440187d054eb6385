#pragma once
// The GHN's weight decoder, from weight-node embeddings to policy weight matrices:
// Linear(hid -> D1)-ReLU-Linear(D1 -> D2)-ReLU-Linear(D2 -> T*T), the output read row-major as a
// T x T tile (T = max_tile). A layer of shape out x in is the top-left block [0:out, 0:in] of the
// tile, repeated when out or in exceeds T, times sqrt(2 / in).
//
// decode() computes only the outputs of the last Linear that the block needs (out * in * D2
// multiply-adds for a layer within one tile instead of T*T*D2); decode_full() is the reference
// way (all T*T rows, then slicing), kept for tests and as the benchmark baseline. The last Linear's
// weight is stored transposed (D2 x T*T, column j = the weights of output j) so that the rows one
// tile row needs are one contiguous block.

#include <algorithm>
#include <array>
#include <cmath>
#include <span>
#include <vector>

#include "nasrl/core/error.hpp"
#include "nasrl/core/init.hpp"
#include "nasrl/core/param.hpp"
#include "nasrl/core/rng.hpp"
#include "nasrl/ghn/config.hpp"
#include "nasrl/ghn/tile_row_gradient.hpp"
#include "nasrl/ghn/tiles.hpp"
#include "nasrl/nn/linear_relu.hpp"
#include "nasrl/nn/loops.hpp"

namespace nasrl::ghn {

template <class Scalar, GhnConfig Config = GhnConfig{}>
class WeightDecoder {
 public:
  static constexpr int hid = Config.hidden;
  static constexpr int d1 = Config.decoder_hidden;
  static constexpr int d2 = Config.decoder_features;
  static constexpr Index tile = Config.max_tile;
  // Tile rows per parallel task of decode() and backward_block() (fixed: results must not
  // depend on the thread count).
  static constexpr Index rows_per_task = 16;
  // Dynamic storage (sizes from Config at run time): every GhnConfig shares one set of Eigen
  // kernels. The per-column loops use stack buffers of compile-time length seen through dynamic
  // maps: fixed-size Eigen vectors of 128 or 256 entries would be unrolled into hundreds of
  // instantiations in every program that trains a GHN.
  using Nodes = Matrix<Scalar>;
  using Features = Matrix<Scalar>;

  struct Workspace {
    Matrix<Scalar> hidden;  // after the first ReLU, one column per weight node
    Features features;      // after the second ReLU
    Vector<Scalar> row;     // one tile row (decode_full)
    Vector<Scalar> full;    // decode_full only
  };
  struct GradWorkspace {
    Features feature_grad;
    Matrix<Scalar> hidden_grad;
    Nodes input_grad;
    Vector<Scalar> row;
    Vector<Scalar> full;
    // backward_block: every layer of the batch in (m, l) order.
    struct Layer {
      const Scalar* features = nullptr;  // d2
      Scalar* feature_grad = nullptr;    // d2
      Index rows = 0;                    // tile rows used
      Index cols = 0;                    // tile columns used
      std::size_t record = 0;            // where its factored record starts
      std::size_t group = 0;             // its (m, l) in the batch
      Index index = 0;
    };
    // One task's rows_per_task tile rows: the layers that use the current row (their part in
    // the row's gradient pass), their normalised gradients of that row (one column each), and
    // their feature gradients summed over the task's rows (one column per layer).
    struct RowTask {
      std::vector<detail::TileRowLayer<Scalar>> layers;
      Matrix<Scalar> tile_rows;
      Matrix<Scalar> feature_grad;
    };
    std::vector<Layer> layers;
    std::vector<RowTask> tasks;
  };

  explicit WeightDecoder(core::Rng& rng) {
    out_weight.resize(d2, tile * tile);
    out_bias.resize(tile * tile, 1);
    hidden_layer.init_fan_in_uniform(rng);
    feature_layer.init_fan_in_uniform(rng);
    core::init_fan_in_uniform(out_weight.value, rng, d2);
    core::init_fan_in_uniform(out_bias.value, rng, d2);
  }

  // The features (input of the last Linear) of every weight node, one column each.
  const Features& features(const Nodes& nodes, Workspace& ws) const {
    hidden_layer.forward(nodes, ws.hidden);
    feature_layer.forward(ws.hidden, ws.features);
    ws.row.resize(tile);
    return ws.features;
  }

  // Decodes the layers of `groups` architectures at once (one, or a HyperPPO meta-batch):
  // target_of(m, l) (out x in) = the normalised tiled block decoded from column l of
  // features_of(m), for l < features_of(m).cols(). Tile row by tile row, so that the decoder rows
  // one tile row needs are read from memory once for all layers of all groups (they stay in
  // cache). Only tile rows [row_begin, row_end): every output is written once, so disjoint row
  // ranges may be decoded in parallel with the same result.
  template <class FeaturesOf, class TargetOf>
  void decode(std::size_t groups, FeaturesOf&& features_of, TargetOf&& target_of, Index row_begin,
              Index row_end) const {
    std::array<Scalar, static_cast<std::size_t>(tile)> row_storage;
    Eigen::Map<Vector<Scalar>> row(row_storage.data(), tile);
    for (Index r = row_begin; r < row_end; ++r)
      for (std::size_t m = 0; m < groups; ++m) {
        const auto& features = features_of(m);
        for (Index l = 0; l < features.cols(); ++l) {
          auto& target = target_of(m, l);
          if (r >= within_tile(target.rows())) continue;
          const Index cols = within_tile(target.cols());
          auto head = row.head(cols);
          head.noalias() =
              out_weight.value.middleCols(r * tile, cols).transpose() * features.col(l);
          head += out_bias.value.col(0).segment(r * tile, cols);
          head *= normaliser(target.cols());
          detail::scatter_tile_row(row, r, tile, target);
        }
      }
  }

  // The tile rows decode() must cover for these targets.
  template <class FeaturesOf, class TargetOf>
  static Index rows_needed(std::size_t groups, FeaturesOf&& features_of, TargetOf&& target_of) {
    Index rows = 0;
    for (std::size_t m = 0; m < groups; ++m)
      for (Index l = 0; l < features_of(m).cols(); ++l)
        rows = std::max(rows, within_tile(target_of(m, l).rows()));
    return rows;
  }

  // Raw (unnormalised) tile column c, rows [0, rows), for many layers at once: out (rows x n) =
  // the decoder outputs r * tile + c for the feature columns z (d2 x n). One GEMM, used by
  // GraphHyperNetwork::estimate_all for all layers of one block shape.
  template <class Features, class Out>
  void decode_tile_column(Index c, Index rows, const Features& z, Out& out) const {
    const Eigen::Map<const Matrix<Scalar>, 0, Eigen::OuterStride<>> lhs(
        out_weight.value.data() + c * d2, d2, rows, Eigen::OuterStride<>(tile * d2));
    const Eigen::Map<const Vector<Scalar>, 0, Eigen::InnerStride<>> bias(
        out_bias.value.data() + c, rows, Eigen::InnerStride<>(tile));
    out.noalias() = lhs.transpose() * z;
    out.colwise() += bias;
  }

  static Index within_tile(Index size) { return std::min<Index>(size, tile); }

  // Same result as decode(), computing all tile * tile outputs first (the reference's way).
  template <class Target>
  void decode_full(Index node, Workspace& ws, Target& target) const {
    ws.full.resize(tile * tile);
    ws.full.noalias() = out_weight.value.transpose() * ws.features.col(node);
    ws.full += out_bias.value.col(0);
    const Scalar scale = normaliser(target.cols());
    for (Index r = 0; r < std::min<Index>(target.rows(), tile); ++r) {
      ws.row.head(tile) = ws.full.segment(r * tile, tile) * scale;
      detail::scatter_tile_row(ws.row, r, tile, target);
    }
  }

  // Sizes the gradient workspace for `nodes` weight nodes (single-group use of backward_block).
  static void begin_backward(Index nodes, GradWorkspace& g) { g.feature_grad.resize(d2, nodes); }

  // The transpose of decode(), for `groups` architectures at once: accumulates the last
  // Linear's gradients from dL/dtarget (grad_of(m, l)) and sets feature_grad_of(m).col(l) (d2 x
  // layers of group m). Every output gradient is a sum over the layers that use it in (m, l)
  // order, and every feature gradient a sum over fixed blocks of rows_per_task tile rows in row
  // order, so the result depends neither on how many groups are batched nor on how parallel(n,
  // task) runs the blocks (each block writes its own outputs). With `factored`, the last
  // Linear's gradients are appended there instead of accumulated (see apply_factored): per
  // layer, in (m, l) order, the record [rows, cols, feature column (d2), normalised tile gradient
  // (rows x cols, row-major)], about out * in values instead of d2 * T * T.
  template <class FeaturesOf, class GradOf, class FeatureGradOf, class Parallel>
  void backward_block(std::size_t groups, FeaturesOf&& features_of, GradOf&& grad_of,
                      FeatureGradOf&& feature_grad_of, GradWorkspace& g,
                      std::vector<Scalar>* factored, Parallel&& parallel) {
    Index max_rows = 0, layers = 0;
    for (std::size_t m = 0; m < groups; ++m) {
      layers += features_of(m).cols();
      for (Index l = 0; l < features_of(m).cols(); ++l)
        max_rows = std::max(max_rows, within_tile(grad_of(m, l).rows()));
    }
    g.layers.resize(static_cast<std::size_t>(layers));
    std::size_t k = 0;
    for (std::size_t m = 0; m < groups; ++m) {
      const auto& features = features_of(m);
      auto feature_grad = feature_grad_of(m);
      for (Index l = 0; l < features.cols(); ++l, ++k) {
        const auto& grad = grad_of(m, l);
        auto& layer = g.layers[k];
        layer = {features.col(l).data(),
                 feature_grad.col(l).data(),
                 within_tile(grad.rows()),
                 within_tile(grad.cols()),
                 0,
                 m,
                 l};
        if (factored == nullptr) continue;
        layer.record = factored->size();
        factored->resize(layer.record + static_cast<std::size_t>(2 + d2 + layer.rows * layer.cols));
        (*factored)[layer.record] = static_cast<Scalar>(layer.rows);
        (*factored)[layer.record + 1] = static_cast<Scalar>(layer.cols);
        Eigen::Map<Vector<Scalar>>(factored->data() + layer.record + 2, d2) = features.col(l);
      }
    }
    const auto tasks = static_cast<std::size_t>((max_rows + rows_per_task - 1) / rows_per_task);
    if (g.tasks.size() < tasks) g.tasks.resize(tasks);  // grows only: no allocation once warm
    parallel(tasks, [&](std::size_t t) {
      auto& task = g.tasks[t];
      task.layers.reserve(static_cast<std::size_t>(layers));
      if (task.tile_rows.cols() < layers) task.tile_rows.resize(tile, layers);
      if (task.feature_grad.cols() < layers) task.feature_grad.resize(d2, layers);
      task.feature_grad.leftCols(layers).setZero();
      const Index begin = static_cast<Index>(t) * rows_per_task;
      for (Index r = begin; r < std::min(max_rows, begin + rows_per_task); ++r)
        backward_tile_row(r, grad_of, g, task, factored);
    });
    // Each layer's feature gradient: its blocks' sums, in block order.
    for (std::size_t i = 0; i < g.layers.size(); ++i) {
      const auto& layer = g.layers[i];
      Eigen::Map<Vector<Scalar>> target(layer.feature_grad, d2);
      const auto column = static_cast<Index>(i);
      target = g.tasks[0].feature_grad.col(column);
      const auto blocks =
          static_cast<std::size_t>((layer.rows + rows_per_task - 1) / rows_per_task);
      for (std::size_t t = 1; t < blocks; ++t) target += g.tasks[t].feature_grad.col(column);
    }
  }

  // Accumulates `scale` times the last Linear's gradients recorded by backward_block(...,
  // factored), record by record: bitwise what backward_block would have accumulated for scale 1.
  // Records are self-delimiting, so the records of several ranks can be applied as one span.
  void apply_factored(std::span<const Scalar> records, Scalar scale = Scalar(1)) {
    std::size_t at = 0;
    while (at < records.size()) {
      core::require(records.size() - at >= static_cast<std::size_t>(2 + d2),
                    "WeightDecoder::apply_factored: truncated record at value ", at, " of ",
                    records.size());
      const Scalar rows_value = records[at];
      const Scalar cols_value = records[at + 1];
      core::require(rows_value >= 1 && rows_value <= tile && cols_value >= 1 &&
                        cols_value <= tile && rows_value == std::floor(rows_value) &&
                        cols_value == std::floor(cols_value),
                    "WeightDecoder::apply_factored: record at value ", at, " has shape ",
                    rows_value, "x", cols_value, ", expected whole numbers in 1..", tile);
      const auto rows = static_cast<Index>(rows_value);
      const auto cols = static_cast<Index>(cols_value);
      const std::size_t length = static_cast<std::size_t>(2 + d2 + rows * cols);
      core::require(records.size() - at >= length,
                    "WeightDecoder::apply_factored: record at value ", at, " needs ", length,
                    " values, ", records.size() - at, " left");
      std::array<Scalar, static_cast<std::size_t>(d2)> features_storage;
      Eigen::Map<Vector<Scalar>> features(features_storage.data(), d2);
      features = scale * Eigen::Map<const Vector<Scalar>>(records.data() + at + 2, d2);
      for (Index r = 0; r < rows; ++r) {
        const Eigen::Map<const Vector<Scalar>> row(records.data() + at + 2 + d2 + r * cols, cols);
        out_weight.grad.middleCols(r * tile, cols).noalias() += features * row.transpose();
        out_bias.grad.col(0).segment(r * tile, cols) += scale * row;
      }
      at += length;
    }
  }

  // Reference counterpart of backward_block: the full tile * tile output gradient.
  template <class Grad>
  void backward_full(Index node, const Workspace& ws, const Grad& target_grad, GradWorkspace& g) {
    g.full.setZero(tile * tile);
    g.row.resize(tile);
    const Scalar scale = normaliser(target_grad.cols());
    for (Index r = 0; r < std::min<Index>(target_grad.rows(), tile); ++r) {
      detail::gather_tile_row(target_grad, r, tile, std::min<Index>(target_grad.cols(), tile),
                              g.row);
      g.full.segment(r * tile, std::min<Index>(target_grad.cols(), tile)) =
          g.row.head(std::min<Index>(target_grad.cols(), tile)) * scale;
    }
    out_weight.grad.noalias() += ws.features.col(node) * g.full.transpose();
    out_bias.grad.col(0) += g.full;
    g.feature_grad.col(node).noalias() = out_weight.value * g.full;
  }

  // From feature_grad (all nodes) to dL/dnodes in g.input_grad; accumulates the first two
  // Linears' gradients.
  void backward_features(const Nodes& nodes, const Workspace& ws, GradWorkspace& g) {
    feature_layer.backward(ws.hidden, ws.features, g.feature_grad, g.hidden_grad);
    hidden_layer.backward(nodes, ws.hidden, g.hidden_grad, g.input_grad);
  }

  static Scalar normaliser(Index fan_in) {
    return static_cast<Scalar>(std::sqrt(2.0 / static_cast<double>(fan_in)));
  }

  template <class F>
  void visit_params(F&& f) {
    visit_all(*this, f);
  }
  template <class F>
  void visit_params(F&& f) const {
    visit_all(*this, f);
  }

  nn::LinearRelu<Scalar> hidden_layer{hid, d1};
  nn::LinearRelu<Scalar> feature_layer{d1, d2};
  core::Param<Scalar> out_weight;            // d2 x tile*tile, transposed (see the header comment)
  core::Param<Scalar, Dynamic, 1> out_bias;  // tile*tile

 private:
  // Tile row r of every layer that uses it: the normalised row gradients into task.tile_rows
  // (and the factored records), then the row's gradient pass (ghn/tile_row_gradient.hpp).
  template <class GradOf>
  void backward_tile_row(Index r, GradOf& grad_of, GradWorkspace& g,
                         typename GradWorkspace::RowTask& task, std::vector<Scalar>* factored) {
    task.layers.clear();
    for (std::size_t k = 0; k < g.layers.size(); ++k) {
      const auto& layer = g.layers[k];
      if (r >= layer.rows) continue;
      const auto& grad = grad_of(layer.group, layer.index);
      auto row = task.tile_rows.col(static_cast<Index>(task.layers.size())).head(layer.cols);
      detail::gather_tile_row(grad, r, tile, layer.cols, row);
      row *= normaliser(grad.cols());
      if (factored != nullptr)
        Eigen::Map<Vector<Scalar>>(factored->data() + layer.record + 2 + d2 + r * layer.cols,
                                   layer.cols) = row;
      task.layers.push_back({layer.features, row.data(), layer.cols,
                             task.feature_grad.col(static_cast<Index>(k)).data()});
    }
    const Index column = r * tile;
    detail::TileRowGradient<Scalar, d2>::accumulate(
        task.layers, out_weight.value.col(column).data(),
        factored == nullptr ? out_weight.grad.col(column).data() : nullptr,
        out_bias.grad.data() + column);
  }

  template <class Self, class F>
  static void visit_all(Self& self, F& f) {
    self.hidden_layer.visit_params(f);
    self.feature_layer.visit_params(f);
    f(self.out_weight);
    f(self.out_bias);
  }
};

}  // namespace nasrl::ghn
