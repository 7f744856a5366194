// Matrix products in bfloat16 with float32 sums (AVX512_BF16): what mixed-
// precision training's big products run on. Debian's OpenBLAS 0.3.21 has no
// sbgemm, so this is chor's own: both operands rounded to bf16 as they are
// packed (once a call), then a register-tiled kernel of vdpbf16ps, which
// does two multiply-adds a float32 lane.
#pragma once
#include <type_traits>

#include "nn/blas.hpp"

namespace chor::nn {

// The CPU runs AVX512_BF16 (and chor's AVX-512 kernels are enabled).
bool gemm_bf16_available();

// C[M,N] = alpha * op(A) op(B) + beta * C, row-major, as nn::gemm, with A and
// B rounded to bfloat16 (to nearest even) and every sum in float32; beta = 0
// does not read C. Needs gemm_bf16_available().
void gemm_bf16(bool trans_a, bool trans_b, int M, int N, int K, float alpha, const float* A, int lda,
               const float* B, int ldb, float beta, float* C, int ldc);

// nn::gemm, or with bf16 (float only) gemm_bf16: a training pass's products in its precision.
template <typename T>
void gemm_in(bool bf16, bool trans_a, bool trans_b, int M, int N, int K, T alpha, const T* A, int lda, const T* B,
             int ldb, T beta, T* C, int ldc) {
  if constexpr (std::is_same_v<T, float>)
    if (bf16) return gemm_bf16(trans_a, trans_b, M, N, K, alpha, A, lda, B, ldb, beta, C, ldc);
  gemm(trans_a, trans_b, M, N, K, alpha, A, lda, B, ldb, beta, C, ldc);
}

}  // namespace chor::nn
