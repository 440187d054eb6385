#pragma once
// Param: a trainable tensor with its gradient; optimiser state lives in the optimiser
// (core/adam.hpp). Components expose their parameters through
// `template <class F> void visit_params(F&& f)`, calling f(param) for each; optimisers, gradient
// clipping and checkpoints are written once against that visitor.

#include <concepts>
#include <type_traits>
#include <utility>

#include "nasrl/core/error.hpp"
#include "nasrl/core/types.hpp"

namespace nasrl::core {

// Param<Scalar> is a matrix, Param<Scalar, Dynamic, 1> a column vector; shapes are run-time
// values (Param(rows, cols), or resize). Every parameter of one scalar type therefore has one of
// two types, so optimisers, clipping and checkpoints are instantiated twice per scalar type, not
// once per layer shape.
template <class Scalar, int Rows = Dynamic, int Cols = Dynamic>
struct Param {
  static_assert(Rows == Dynamic && (Cols == Dynamic || Cols == 1),
                "Param: shapes are run-time values (Param(rows, cols)); only Cols = 1, a column "
                "vector, is a compile-time choice");
  using scalar_type = Scalar;
  using MatrixType = std::conditional_t<Cols == 1, Vector<Scalar>, Matrix<Scalar>>;

  MatrixType value;
  MatrixType grad;
  // Multiplies the optimiser's learning rate for this tensor (e.g. DARTS' α with its own rate).
  // Configuration, not state: checkpoints do not store it.
  double learning_rate_scale = 1.0;

  Param() = default;
  Param(Index rows, Index cols) { resize(rows, cols); }

  void resize(Index rows, Index cols) {
    require(rows >= 0 && cols >= 0, "Param::resize: shape ", rows, "x", cols,
            " is negative, expected non-negative sizes");
    require(Cols == Dynamic || cols == Cols, "Param::resize: shape ", rows, "x", cols,
            ", expected a column vector (", Cols, " column)");
    value.setZero(rows, cols);
    grad.setZero(rows, cols);
  }

  void zero_grad() { grad.setZero(); }
  [[nodiscard]] Index rows() const { return value.rows(); }
  [[nodiscard]] Index cols() const { return value.cols(); }
  [[nodiscard]] Index size() const { return value.size(); }
};

// Anything that lists its parameters through visit_params.
template <class Model>
concept HasParams = requires(Model& model) {
  model.visit_params([](auto&) {});
};

template <class... Models>
void zero_grad(Models&... models) {
  (models.visit_params([](auto& param) { param.zero_grad(); }), ...);
}

template <class... Models>
Index num_params(Models&... models) {
  Index count = 0;
  (models.visit_params([&](auto& param) { count += param.size(); }), ...);
  return count;
}

}  // namespace nasrl::core
