// Row-major matrix products on the BLAS, for float and double alike, so that
// the same layer code runs in float for speed and in double for gradient checks.
#pragma once
#include <cblas.h>

#include <algorithm>
#include <cstddef>

namespace chor::nn {

// C[M,N] = alpha * op(A) op(B) + beta * C, row-major; op(X) = X or X^T.
// One row (single-stream generation) goes to the matrix-vector product,
// which reads the weights once without GEMM's packing.
inline void gemm(bool trans_a, bool trans_b, int M, int N, int K, float alpha, const float* A, int lda,
                 const float* B, int ldb, float beta, float* C, int ldc) {
  if (M == 1 && !trans_a) {
    // c = op(B)^T a: B is [N, K] when transposed (c = B a), else [K, N] (c = B^T a).
    if (trans_b) cblas_sgemv(CblasRowMajor, CblasNoTrans, N, K, alpha, B, ldb, A, 1, beta, C, 1);
    else cblas_sgemv(CblasRowMajor, CblasTrans, K, N, alpha, B, ldb, A, 1, beta, C, 1);
    return;
  }
  cblas_sgemm(CblasRowMajor, trans_a ? CblasTrans : CblasNoTrans, trans_b ? CblasTrans : CblasNoTrans, M, N, K,
              alpha, A, lda, B, ldb, beta, C, ldc);
}

inline void gemm(bool trans_a, bool trans_b, int M, int N, int K, double alpha, const double* A, int lda,
                 const double* B, int ldb, double beta, double* C, int ldc) {
  cblas_dgemm(CblasRowMajor, trans_a ? CblasTrans : CblasNoTrans, trans_b ? CblasTrans : CblasNoTrans, M, N, K,
              alpha, A, lda, B, ldb, beta, C, ldc);
}

// out[r, :] = bias for every row: the starting value a GEMM then adds onto.
template <typename T>
void broadcast_rows(const T* bias, int rows, int cols, T* out) {
  for (int r = 0; r < rows; ++r) std::copy(bias, bias + cols, out + static_cast<std::size_t>(r) * cols);
}

// sums[k] += sum over rows of d[r, k]: a bias's gradient.
template <typename T>
void add_column_sums(const T* d, int rows, int cols, T* sums) {
  for (int r = 0; r < rows; ++r) {
    const T* row = d + static_cast<std::size_t>(r) * cols;
    for (int k = 0; k < cols; ++k) sums[k] += row[k];
  }
}

}  // namespace chor::nn
