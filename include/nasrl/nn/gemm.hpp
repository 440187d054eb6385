#pragma once
// The three products of a dense layer's forward and backward, through Eigen's GEMM, or — in a
// program built with NASRL_USE_BLAS (link nasrl::blas) — through the BLAS library's sgemm/dgemm
// when the product has at least NASRL_BLAS_MIN_MULTIPLY_ADDS multiply-adds. Eigen's own kernels win
// for the small products a policy runs per step; a tuned BLAS wins for the wide layers of large
// architectures on CPUs where Eigen's blocking is weaker (measured in benchmarks/README, "Big
// layers without AVX-512, and the BLAS backend").
// Define NASRL_USE_BLAS in every translation unit of a program or in none: the layers' inline
// code differs. Run the BLAS single-threaded (OPENBLAS_NUM_THREADS=1): nasrl parallelises
// above it.

#include "nasrl/core/types.hpp"

#ifdef NASRL_USE_BLAS
#include <type_traits>

extern "C" {
// The reference BLAS interface (Fortran symbols), which every BLAS library exports.
void sgemm_(const char* trans_a, const char* trans_b, const int* m, const int* n, const int* k,
            const float* alpha, const float* a, const int* lda, const float* b, const int* ldb,
            const float* beta, float* c, const int* ldc);
void dgemm_(const char* trans_a, const char* trans_b, const int* m, const int* n, const int* k,
            const double* alpha, const double* a, const int* lda, const double* b, const int* ldb,
            const double* beta, double* c, const int* ldc);
}
#endif

namespace nasrl::nn {

#ifdef NASRL_USE_BLAS
#ifndef NASRL_BLAS_MIN_MULTIPLY_ADDS
#define NASRL_BLAS_MIN_MULTIPLY_ADDS 16777216
#endif
inline constexpr Index blas_min_multiply_adds = NASRL_BLAS_MIN_MULTIPLY_ADDS;

namespace detail {
// c = beta c + op(a) op(b), c m x n, column-major; false where the BLAS is not used.
template <class C, class A, class B>
bool blas_product(char trans_a, char trans_b, const A& a, const B& b, C& c, bool accumulate) {
  using Scalar = typename C::Scalar;
  const Index k = trans_a == 'N' ? a.cols() : a.rows();
  if constexpr (!std::is_same_v<Scalar, float> && !std::is_same_v<Scalar, double>) {
    return false;
  } else {
    if (c.rows() * c.cols() * k < blas_min_multiply_adds) return false;
    const int m = int(c.rows()), n = int(c.cols()), depth = int(k);
    const int lda = int(a.outerStride()), ldb = int(b.outerStride()), ldc = int(c.outerStride());
    const Scalar one = 1, beta = accumulate ? 1 : 0;
    if constexpr (std::is_same_v<Scalar, float>)
      sgemm_(&trans_a, &trans_b, &m, &n, &depth, &one, a.data(), &lda, b.data(), &ldb, &beta,
             c.data(), &ldc);
    else
      dgemm_(&trans_a, &trans_b, &m, &n, &depth, &one, a.data(), &lda, b.data(), &ldb, &beta,
             c.data(), &ldc);
    return true;
  }
}
}  // namespace detail
#endif

// c += a b (the forward: output += W X).
template <class C, class A, class B>
void add_product(C& c, const A& a, const B& b) {
#ifdef NASRL_USE_BLAS
  if (detail::blas_product('N', 'N', a, b, c, true)) return;
#endif
  c.noalias() += a * b;
}

// c += a bᵀ (the weight gradient: dW += dZ Xᵀ).
template <class C, class A, class B>
void add_product_transposed_rhs(C& c, const A& a, const B& b) {
#ifdef NASRL_USE_BLAS
  if (detail::blas_product('N', 'T', a, b, c, true)) return;
#endif
  c.noalias() += a * b.transpose();
}

// c = aᵀ b (the input gradient: dX = Wᵀ dZ); c is already sized.
template <class C, class A, class B>
void set_product_transposed_lhs(C& c, const A& a, const B& b) {
#ifdef NASRL_USE_BLAS
  if (detail::blas_product('T', 'N', a, b, c, false)) return;
#endif
  c.noalias() = a.transpose() * b;
}

}  // namespace nasrl::nn
