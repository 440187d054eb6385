#pragma once
// Activation<Scalar, Dim, Act>: an activation as a stand-alone layer (for Sequential).

#include "nasrl/nn/activation.hpp"
#include "nasrl/nn/layer.hpp"

namespace nasrl::nn {

template <class Scalar, int Dim, class Act>
class Activation {
 public:
  using scalar_type = Scalar;
  static constexpr int in_dim = Dim;
  static constexpr int out_dim = Dim;

  Activation() requires(Dim != Dynamic) : size_(Dim) {}
  explicit Activation(Index size) : size_(size) {
    core::require(size > 0 && (Dim == Dynamic || size == Dim), "Activation: size ", size,
                  ", expected ", Dim == Dynamic ? "a positive size" : "the compile-time size");
  }

  [[nodiscard]] Index input_size() const { return size_; }
  [[nodiscard]] Index output_size() const { return size_; }

  template <class Derived>
  const Batch<Scalar, Dim>& forward(const Eigen::MatrixBase<Derived>& x) {
    require_rows(x, size_, "Activation::forward");
    output_.resize(size_, x.cols());
    output_.array() = Act::apply(x.derived().array());
    return output_;
  }

  template <class Derived>
  const Batch<Scalar, Dim>& backward(const Eigen::MatrixBase<Derived>& dy) {
    core::require(dy.rows() == size_ && dy.cols() == output_.cols(),
                  "Activation::backward: ", "gradient is ", dy.rows(), "x", dy.cols(),
                  ", expected ", size_, "x", output_.cols());
    input_grad_.resize(size_, dy.cols());
    input_grad_.array() = dy.derived().array() * Act::derivative_from_output(output_.array());
    return input_grad_;
  }

  template <class F>
  void visit_params(F&&) {}

 private:
  Index size_;
  Batch<Scalar, Dim> output_;
  Batch<Scalar, Dim> input_grad_;
};

}  // namespace nasrl::nn
