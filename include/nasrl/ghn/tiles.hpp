#pragma once
// How a decoded max_tile x max_tile tile covers a layer (ghn/weight_decoder.hpp): a layer of shape
// out x in is the tile's top-left block, repeated when out or in exceeds the tile.

#include <algorithm>

#include "nasrl/core/types.hpp"

namespace nasrl::ghn::detail {

// target(i, j) += or = row(j % tile) for the rows i = r, r + tile, ... of target.
template <class Row, class Target>
void scatter_tile_row(const Row& row, Index r, Index tile, Target& target) {
  const Index in = target.cols();
  for (Index i = r; i < target.rows(); i += tile)
    for (Index j0 = 0; j0 < in; j0 += tile) {
      const Index w = std::min(tile, in - j0);
      target.row(i).segment(j0, w) = row.head(w).transpose();
    }
}
// row[0:C] = sum over the copies of tile row r in grad (the transpose of scatter_tile_row).
template <class Grad, class Row>
void gather_tile_row(const Grad& grad, Index r, Index tile, Index width, Row& row) {
  row.head(width).setZero();
  const Index in = grad.cols();
  for (Index i = r; i < grad.rows(); i += tile)
    for (Index j0 = 0; j0 < in; j0 += tile) {
      const Index w = std::min(tile, in - j0);
      row.head(w) += grad.row(i).segment(j0, w).transpose();
    }
}
// weight(:, j) = scale * column(0:rows) in every tile of the columns j = c, c + tile, ... of
// weight (the column form of scatter_tile_row, for a decoded tile column).
template <class Column, class Weight, class Scalar>
void scatter_tile_column(const Column& column, Index c, Index tile, Scalar scale, Weight& weight) {
  for (Index j = c; j < weight.cols(); j += tile)
    for (Index i0 = 0; i0 < weight.rows(); i0 += tile) {
      const Index h = std::min(tile, weight.rows() - i0);
      weight.col(j).segment(i0, h) = scale * column.head(h);
    }
}

}  // namespace nasrl::ghn::detail
