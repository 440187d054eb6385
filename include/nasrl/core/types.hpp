#pragma once
// Eigen aliases. Batches are column-major with one sample per column (design.md §2).

#include <Eigen/Core>

namespace nasrl {

inline constexpr int Dynamic = Eigen::Dynamic;
using Index = Eigen::Index;

template <class Scalar, int Rows = Dynamic, int Cols = Dynamic>
using Matrix = Eigen::Matrix<Scalar, Rows, Cols>;

template <class Scalar, int Rows = Dynamic>
using Vector = Eigen::Matrix<Scalar, Rows, 1>;

// A batch of samples of dimension Rows: Rows x batch.
template <class Scalar, int Rows = Dynamic>
using Batch = Eigen::Matrix<Scalar, Rows, Dynamic>;

}  // namespace nasrl
