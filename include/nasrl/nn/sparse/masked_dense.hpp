#pragma once
// MaskedDense: Y = act((M ⊙ W) X + b) with a fixed binary mask M (1 = connection present): the
// dense layer (nn/dense.hpp) with MaskedWeightMap. The forward pass applies M ⊙ W, so the layer is
// exactly the masked function whatever W holds, and the gradient of a masked entry is exactly
// zero. Initialisers store masked entries as zeros; with a zero gradient Adam's moments for them
// stay zero and its update m / (sqrt(v) + eps) is zero too, so they stay zero through training.
// apply_mask() re-zeroes them after W was written from outside (a checkpoint of another model, a
// hand edit).

#include "nasrl/nn/dense.hpp"

namespace nasrl::nn::sparse {

template <class Scalar>
class MaskedWeightMap {
 public:
  static constexpr const char* layer_name = "MaskedDense";

  // mask: outputs x inputs, every entry 0 or 1.
  template <class Derived>
  explicit MaskedWeightMap(const Eigen::MatrixBase<Derived>& mask) {
    core::require(mask.rows() > 0 && mask.cols() > 0, "MaskedDense: mask is ", mask.rows(), "x",
                  mask.cols(), ", expected positive sizes");
    for (Index j = 0; j < mask.cols(); ++j)
      for (Index i = 0; i < mask.rows(); ++i) {
        const double entry = static_cast<double>(mask(i, j));
        core::require(entry == 0.0 || entry == 1.0, "MaskedDense: mask(", i, ", ", j, ") = ", entry,
                      ", expected 0 or 1");
      }
    mask_ = mask.template cast<Scalar>();
    weight_grad_.setZero(mask.rows(), mask.cols());
    masked_weight_.setZero(mask.rows(), mask.cols());
  }

  [[nodiscard]] const Matrix<Scalar>& mask() const { return mask_; }
  void apply(core::Param<Scalar>& weight) const { weight.value.array() *= mask_.array(); }

  [[nodiscard]] std::pair<Index, Index> resize(Index outputs, Index inputs) const {
    core::require(outputs == mask_.rows() && inputs == mask_.cols(), "MaskedDense: shape ", inputs,
                  " -> ", outputs, ", expected the mask's ", mask_.cols(), " -> ", mask_.rows());
    return {outputs, inputs};
  }
  // Orthogonal on the full matrix, then masked.
  void init_orthogonal(core::Param<Scalar>& weight, core::Rng& rng, double gain) const {
    core::init_orthogonal(weight.value, rng, gain);
    apply(weight);
  }
  void prepare(const core::Param<Scalar>& weight) {
    masked_weight_.noalias() = weight.value.cwiseProduct(mask_);
  }
  template <class Out, class In>
  void add_product(const core::Param<Scalar>& /*weight*/, Out& out, const In& x) const {
    nn::add_product(out, masked_weight_, x);
  }
  template <class Dz, class In, class Dx>
  void backward(core::Param<Scalar>& weight, const Dz& dz, const In& x, Dx& dx) {
    weight_grad_.noalias() = dz * x.transpose();
    weight.grad.array() += weight_grad_.array() * mask_.array();
    set_product_transposed_lhs(dx, masked_weight_, dz);
  }
  template <class F>
  void visit_params(F&& /*f*/) {}

 private:
  Matrix<Scalar> mask_;
  Matrix<Scalar> weight_grad_;
  Matrix<Scalar> masked_weight_;
};

template <class Scalar, int In = Dynamic, int Out = Dynamic, class Act = Identity>
class MaskedDense : public Dense<Scalar, In, Out, Act, MaskedWeightMap<Scalar>> {
  using Base = Dense<Scalar, In, Out, Act, MaskedWeightMap<Scalar>>;

 public:
  // mask: outputs x inputs, every entry 0 or 1.
  template <class Derived>
  explicit MaskedDense(const Eigen::MatrixBase<Derived>& mask)
      : Base(mask.cols(), mask.rows(), MaskedWeightMap<Scalar>(mask)) {}

  [[nodiscard]] const Matrix<Scalar>& mask() const { return this->weight_map().mask(); }
  // Connections present (the trainable weights; the bias is not counted).
  [[nodiscard]] Index connections() const { return static_cast<Index>(mask().sum()); }

  void apply_mask() { this->weight_map().apply(this->weight); }
};

}  // namespace nasrl::nn::sparse
