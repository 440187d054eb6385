#pragma once
// MaskedDense: Y = act((M ⊙ W) X + b) with a fixed binary mask M (1 = connection present). The
// forward pass applies M ⊙ W, so the layer is exactly the masked function whatever W holds, and
// the gradient of a masked entry is exactly zero. Initialisers store masked entries as zeros;
// with a zero gradient Adam's moments for them stay zero and its update m / (sqrt(v) + eps) is
// zero too, so they stay zero through training. apply_mask() re-zeroes them after W was written
// from outside (a checkpoint of another model, a hand edit).

#include "nasrl/core/init.hpp"
#include "nasrl/core/rng.hpp"
#include "nasrl/nn/activation.hpp"
#include "nasrl/nn/layer.hpp"

namespace nasrl::nn::sparse {

template <class Scalar, int In = Dynamic, int Out = Dynamic, class Act = Identity>
class MaskedDense {
 public:
  using scalar_type = Scalar;
  using activation = Act;
  static constexpr int in_dim = In;
  static constexpr int out_dim = Out;
  using InputBatch = Batch<Scalar, In>;
  using OutputBatch = Batch<Scalar, Out>;
  using WeightMatrix = Matrix<Scalar, Out, In>;

  // mask: outputs x inputs, every entry 0 or 1.
  template <class Derived>
  explicit MaskedDense(const Eigen::MatrixBase<Derived>& mask) {
    core::require(mask.rows() > 0 && mask.cols() > 0, "MaskedDense: mask is ", mask.rows(), "x",
                  mask.cols(), ", expected positive sizes");
    core::require((In == Dynamic || mask.cols() == In) && (Out == Dynamic || mask.rows() == Out),
                  "MaskedDense: mask is ", mask.rows(), "x", mask.cols(),
                  ", expected the compile-time ", Out, "x", In);
    for (Index j = 0; j < mask.cols(); ++j)
      for (Index i = 0; i < mask.rows(); ++i) {
        const double entry = static_cast<double>(mask(i, j));
        core::require(entry == 0.0 || entry == 1.0, "MaskedDense: mask(", i, ", ", j, ") = ", entry,
                      ", expected 0 or 1");
      }
    mask_ = mask.template cast<Scalar>();
    weight.resize(mask.rows(), mask.cols());
    bias.resize(mask.rows(), 1);
    weight_grad_.setZero(mask.rows(), mask.cols());
    masked_weight_.setZero(mask.rows(), mask.cols());
  }

  [[nodiscard]] Index input_size() const { return weight.cols(); }
  [[nodiscard]] Index output_size() const { return weight.rows(); }
  [[nodiscard]] const WeightMatrix& mask() const { return mask_; }
  // Connections present (the trainable weights; the bias is not counted).
  [[nodiscard]] Index connections() const { return static_cast<Index>(mask_.sum()); }

  void apply_mask() { weight.value.array() *= mask_.array(); }

  // Orthogonal weights with gain on the full matrix, then masked; zero bias.
  void init_orthogonal(core::Rng& rng, double gain) {
    core::init_orthogonal(weight.value, rng, gain);
    apply_mask();
    bias.value.setZero();
  }

  template <class Derived>
  const OutputBatch& forward(const Eigen::MatrixBase<Derived>& x) {
    require_rows(x, input_size(), "MaskedDense::forward");
    masked_weight_.noalias() = weight.value.cwiseProduct(mask_);
    input_ = x;
    output_.resize(output_size(), x.cols());
    output_.colwise() = bias.value.col(0);
    output_.noalias() += masked_weight_ * input_;
    if constexpr (!std::is_same_v<Act, Identity>) output_.array() = Act::apply(output_.array());
    return output_;
  }

  // Requires a preceding forward() with the same batch.
  template <class Derived>
  const InputBatch& backward(const Eigen::MatrixBase<Derived>& dy) {
    core::require(dy.rows() == output_size() && dy.cols() == output_.cols(),
                  "MaskedDense::backward: gradient is ", dy.rows(), "x", dy.cols(), ", expected ",
                  output_size(), "x", output_.cols(), " (the shape of the last forward output)");
    pre_activation_grad_.resize(output_size(), output_.cols());
    if constexpr (!std::is_same_v<Act, Identity>)
      pre_activation_grad_.array() = dy.array() * Act::derivative_from_output(output_.array());
    else
      pre_activation_grad_ = dy;
    weight_grad_.noalias() = pre_activation_grad_ * input_.transpose();
    weight.grad.array() += weight_grad_.array() * mask_.array();
    bias.grad.col(0) += pre_activation_grad_.rowwise().sum();
    input_grad_.resize(input_size(), output_.cols());
    input_grad_.noalias() = masked_weight_.transpose() * pre_activation_grad_;
    return input_grad_;
  }

  template <class F>
  void visit_params(F&& f) {
    f(weight);
    f(bias);
  }

  [[nodiscard]] const OutputBatch& output() const { return output_; }

  core::Param<Scalar> weight;
  core::Param<Scalar, Dynamic, 1> bias;

 private:
  WeightMatrix mask_;
  WeightMatrix weight_grad_;
  WeightMatrix masked_weight_;
  InputBatch input_;
  OutputBatch output_;
  OutputBatch pre_activation_grad_;
  InputBatch input_grad_;
};

}  // namespace nasrl::nn::sparse
