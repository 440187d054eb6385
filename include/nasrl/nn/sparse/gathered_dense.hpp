#pragma once
// GatheredDense: an explicitly sparse layer stored compactly, y_j = act(b_j + sum_p w_p x_{i_p})
// over unit j's connections p only (CSR layout: unit j owns entries offsets[j] .. offsets[j+1]):
// the dense layer (nn/dense.hpp) with GatheredWeightMap, whose weight Param holds one entry per
// connection. Same function as MaskedDense with the connectivity's mask, at a cost proportional
// to the connections instead of inputs x outputs. Run-time shapes only.

#include <cstddef>
#include <vector>

#include "nasrl/nn/dense.hpp"
#include "nasrl/nn/sparse/connectivity.hpp"

namespace nasrl::nn::sparse {

template <class Scalar>
class GatheredWeightMap {
 public:
  static constexpr const char* layer_name = "GatheredDense";

  explicit GatheredWeightMap(const Connectivity& connectivity)
      : inputs_(connectivity.inputs), outputs_(connectivity.outputs()) {
    validate(connectivity);
    offsets_.push_back(0);
    for (const auto& unit : connectivity.unit_inputs) {
      for (const Index i : unit) sources_.push_back(i);
      offsets_.push_back(static_cast<Index>(sources_.size()));
    }
  }

  std::pair<Index, Index> resize(Index outputs, Index inputs) const {
    core::require(outputs == outputs_ && inputs == inputs_, "GatheredDense: shape ", inputs, " -> ",
                  outputs, ", expected the connectivity's ", inputs_, " -> ", outputs_);
    return {static_cast<Index>(sources_.size()), 1};
  }

  // The equivalent outputs x inputs weight matrix (zeros where no connection exists).
  [[nodiscard]] Matrix<Scalar> dense(const core::Param<Scalar>& weight) const {
    Matrix<Scalar> result = Matrix<Scalar>::Zero(outputs_, inputs_);
    for (Index j = 0; j < outputs_; ++j)
      for (Index p = begin(j); p < end(j); ++p) result(j, source(p)) = weight.value(p, 0);
    return result;
  }
  // Reads the connected entries of an outputs x inputs matrix (the rest is ignored).
  template <class Derived>
  void set_from_dense(core::Param<Scalar>& weight, const Eigen::MatrixBase<Derived>& dense) const {
    core::require(dense.rows() == outputs_ && dense.cols() == inputs_,
                  "GatheredDense::set_from_dense: matrix is ", dense.rows(), "x", dense.cols(),
                  ", expected ", outputs_, "x", inputs_);
    for (Index j = 0; j < outputs_; ++j)
      for (Index p = begin(j); p < end(j); ++p)
        weight.value(p, 0) = static_cast<Scalar>(dense(j, source(p)));
  }

  // An orthogonal outputs x inputs matrix with gain, restricted to the connections (the same
  // values a MaskedDense of this connectivity gets from the same generator).
  void init_orthogonal(core::Param<Scalar>& weight, core::Rng& rng, double gain) const {
    Matrix<Scalar> full(outputs_, inputs_);
    core::init_orthogonal(full, rng, gain);
    set_from_dense(weight, full);
  }
  void prepare(const core::Param<Scalar>& /*weight*/) const {}
  template <class Out, class In>
  void add_product(const core::Param<Scalar>& weight, Out& out, const In& x) const {
    const Scalar* w = weight.value.data();
    for (Index b = 0; b < x.cols(); ++b) {
      const Scalar* in = x.col(b).data();
      Scalar* y = out.col(b).data();
      for (Index j = 0; j < outputs_; ++j) {
        Scalar sum = y[j];
        for (Index p = begin(j); p < end(j); ++p) sum += w[p] * in[source(p)];
        y[j] = sum;
      }
    }
  }
  template <class Dz, class In, class Dx>
  void backward(core::Param<Scalar>& weight, const Dz& dz, const In& x, Dx& dx) const {
    dx.setZero();
    const Scalar* w = weight.value.data();
    Scalar* w_grad = weight.grad.data();
    for (Index b = 0; b < x.cols(); ++b) {
      const Scalar* in = x.col(b).data();
      const Scalar* dz_b = dz.col(b).data();
      Scalar* dx_b = dx.col(b).data();
      for (Index j = 0; j < outputs_; ++j)
        for (Index p = begin(j); p < end(j); ++p) {
          w_grad[p] += dz_b[j] * in[source(p)];
          dx_b[source(p)] += w[p] * dz_b[j];
        }
    }
  }
  template <class F>
  void visit_params(F&& /*f*/) {}

 private:
  [[nodiscard]] Index begin(Index unit) const { return offsets_[static_cast<std::size_t>(unit)]; }
  [[nodiscard]] Index end(Index unit) const { return offsets_[static_cast<std::size_t>(unit) + 1]; }
  [[nodiscard]] Index source(Index p) const { return sources_[static_cast<std::size_t>(p)]; }

  Index inputs_;
  Index outputs_;
  std::vector<Index> offsets_;
  std::vector<Index> sources_;
};

template <class Scalar, class Act = Identity>
class GatheredDense : public Dense<Scalar, Dynamic, Dynamic, Act, GatheredWeightMap<Scalar>> {
  using Base = Dense<Scalar, Dynamic, Dynamic, Act, GatheredWeightMap<Scalar>>;

 public:
  explicit GatheredDense(const Connectivity& connectivity)
      : Base(connectivity.inputs, connectivity.outputs(), GatheredWeightMap<Scalar>(connectivity)) {
  }

  [[nodiscard]] Index connections() const { return this->weight.size(); }
  // The equivalent outputs x inputs weight matrix (zeros where no connection exists).
  [[nodiscard]] Matrix<Scalar> dense_weight() const {
    return this->weight_map().dense(this->weight);
  }
  // Reads the connected entries of an outputs x inputs matrix (the rest is ignored).
  template <class Derived>
  void set_from_dense(const Eigen::MatrixBase<Derived>& dense) {
    this->weight_map().set_from_dense(this->weight, dense);
  }
};

}  // namespace nasrl::nn::sparse
