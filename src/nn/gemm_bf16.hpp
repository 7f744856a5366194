// Matrix products in bfloat16 with float32 sums (AVX512_BF16): what mixed-
// precision training's big products run on. Debian's OpenBLAS 0.3.21 has no
// sbgemm, so this is chor's own: both operands rounded to bf16 as they are
// packed (once a call), then a register-tiled kernel of vdpbf16ps, which
// does two multiply-adds a float32 lane.
#pragma once

namespace chor::nn {

// The CPU runs AVX512_BF16 (and chor's AVX-512 kernels are enabled).
bool gemm_bf16_available();

// C[M,N] = alpha * op(A) op(B) + beta * C, row-major, as nn::gemm, with A and
// B rounded to bfloat16 (to nearest even) and every sum in float32; beta = 0
// does not read C. Needs gemm_bf16_available().
void gemm_bf16(bool trans_a, bool trans_b, int M, int N, int K, float alpha, const float* A, int lda,
               const float* B, int ldb, float beta, float* C, int ldc);

}  // namespace chor::nn
