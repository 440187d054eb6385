#pragma once
// GatheredDense: an explicitly sparse layer stored compactly, y_j = act(b_j + sum_p w_p x_{i_p})
// over unit j's connections p only (CSR layout: unit j owns entries offsets[j] .. offsets[j+1]).
// Same function as MaskedDense with the connectivity's mask, at a cost proportional to the
// connections instead of inputs x outputs. Run-time shapes only.

#include <cstddef>
#include <vector>

#include "nasrl/core/init.hpp"
#include "nasrl/core/rng.hpp"
#include "nasrl/nn/activation.hpp"
#include "nasrl/nn/layer.hpp"
#include "nasrl/nn/sparse/connectivity.hpp"

namespace nasrl::nn::sparse {

template <class Scalar, class Act = Identity>
class GatheredDense {
 public:
  using scalar_type = Scalar;
  using activation = Act;
  static constexpr int in_dim = Dynamic;
  static constexpr int out_dim = Dynamic;
  using InputBatch = Batch<Scalar, Dynamic>;
  using OutputBatch = Batch<Scalar, Dynamic>;

  explicit GatheredDense(const Connectivity& connectivity)
      : inputs_(connectivity.inputs), outputs_(connectivity.outputs()) {
    validate(connectivity);
    offsets_.push_back(0);
    for (const auto& unit : connectivity.unit_inputs) {
      for (const Index i : unit) sources_.push_back(i);
      offsets_.push_back(static_cast<Index>(sources_.size()));
    }
    weight.resize(static_cast<Index>(sources_.size()), 1);
    bias.resize(outputs_, 1);
  }

  [[nodiscard]] Index input_size() const { return inputs_; }
  [[nodiscard]] Index output_size() const { return outputs_; }
  [[nodiscard]] Index connections() const { return weight.size(); }

  // The equivalent outputs x inputs weight matrix (zeros where no connection exists).
  [[nodiscard]] Matrix<Scalar> dense_weight() const {
    Matrix<Scalar> result = Matrix<Scalar>::Zero(outputs_, inputs_);
    for (Index j = 0; j < outputs_; ++j)
      for (Index p = begin(j); p < end(j); ++p) result(j, source(p)) = weight.value(p, 0);
    return result;
  }
  // Reads the connected entries of an outputs x inputs matrix (the rest is ignored).
  template <class Derived>
  void set_from_dense(const Eigen::MatrixBase<Derived>& dense) {
    core::require(dense.rows() == outputs_ && dense.cols() == inputs_,
                  "GatheredDense::set_from_dense: matrix is ", dense.rows(), "x", dense.cols(),
                  ", expected ", outputs_, "x", inputs_);
    for (Index j = 0; j < outputs_; ++j)
      for (Index p = begin(j); p < end(j); ++p)
        weight.value(p, 0) = static_cast<Scalar>(dense(j, source(p)));
  }

  // Orthogonal outputs x inputs matrix with gain, restricted to the connections (the same values
  // a MaskedDense of this connectivity gets from the same generator); zero bias.
  void init_orthogonal(core::Rng& rng, double gain) {
    Matrix<Scalar> full(outputs_, inputs_);
    core::init_orthogonal(full, rng, gain);
    set_from_dense(full);
    bias.value.setZero();
  }

  template <class Derived>
  const OutputBatch& forward(const Eigen::MatrixBase<Derived>& x) {
    require_rows(x, input_size(), "GatheredDense::forward");
    input_ = x;
    output_.resize(outputs_, x.cols());
    const Scalar* w = weight.value.data();
    for (Index b = 0; b < x.cols(); ++b) {
      const Scalar* in = input_.col(b).data();
      Scalar* out = output_.col(b).data();
      for (Index j = 0; j < outputs_; ++j) {
        Scalar sum = bias.value(j, 0);
        for (Index p = begin(j); p < end(j); ++p) sum += w[p] * in[source(p)];
        out[j] = sum;
      }
    }
    if constexpr (!std::is_same_v<Act, Identity>) output_.array() = Act::apply(output_.array());
    return output_;
  }

  // Requires a preceding forward() with the same batch.
  template <class Derived>
  const InputBatch& backward(const Eigen::MatrixBase<Derived>& dy) {
    core::require(dy.rows() == outputs_ && dy.cols() == output_.cols(),
                  "GatheredDense::backward: gradient is ", dy.rows(), "x", dy.cols(), ", expected ",
                  outputs_, "x", output_.cols(), " (the shape of the last forward output)");
    pre_activation_grad_.resize(outputs_, output_.cols());
    if constexpr (!std::is_same_v<Act, Identity>)
      pre_activation_grad_.array() = dy.array() * Act::derivative_from_output(output_.array());
    else
      pre_activation_grad_ = dy;
    input_grad_.setZero(inputs_, output_.cols());
    const Scalar* w = weight.value.data();
    Scalar* w_grad = weight.grad.data();
    for (Index b = 0; b < output_.cols(); ++b) {
      const Scalar* in = input_.col(b).data();
      const Scalar* dz = pre_activation_grad_.col(b).data();
      Scalar* dx = input_grad_.col(b).data();
      for (Index j = 0; j < outputs_; ++j)
        for (Index p = begin(j); p < end(j); ++p) {
          w_grad[p] += dz[j] * in[source(p)];
          dx[source(p)] += w[p] * dz[j];
        }
    }
    bias.grad.col(0) += pre_activation_grad_.rowwise().sum();
    return input_grad_;
  }

  template <class F>
  void visit_params(F&& f) {
    f(weight);
    f(bias);
  }

  [[nodiscard]] const OutputBatch& output() const { return output_; }

  core::Param<Scalar, Dynamic, 1> weight;  // one entry per connection, in CSR order
  core::Param<Scalar, Dynamic, 1> bias;

 private:
  [[nodiscard]] Index begin(Index unit) const { return offsets_[static_cast<std::size_t>(unit)]; }
  [[nodiscard]] Index end(Index unit) const { return offsets_[static_cast<std::size_t>(unit) + 1]; }
  [[nodiscard]] Index source(Index p) const { return sources_[static_cast<std::size_t>(p)]; }

  Index inputs_;
  Index outputs_;
  std::vector<Index> offsets_;
  std::vector<Index> sources_;
  InputBatch input_;
  OutputBatch output_;
  OutputBatch pre_activation_grad_;
  InputBatch input_grad_;
};

}  // namespace nasrl::nn::sparse
