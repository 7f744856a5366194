// bfloat16 GEMM: op(A) packed as blocks of 12 rows, op(B) as panels of 32
// columns, both as bf16 pairs along K (the k and k + 1 vdpbf16ps multiplies
// in one 32-bit lane); each tile of C, 12 x 32, sums in 24 zmm registers.
// Packing converts with vector instructions straight into the blocks, along
// whichever direction the operand's memory is contiguous.
#include "nn/gemm_bf16.hpp"

#include <immintrin.h>
#include <omp.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <vector>

#include "nn/bf16_pairs.hpp"
#include "nn/lstm_kernels.hpp"

namespace chor::nn {

namespace {

constexpr int kRows = 12;  // rows of a tile: one broadcast of A each
constexpr int kCols = 32;  // columns of a tile: two zmm of B
constexpr int kPairCols = 2 * kCols;  // bf16 values of a packed B panel per pair of k
// K is taken 512 at a time: the packed operands stay a few MB (M x 1 KB and N x 1 KB) and a B panel's chunk
// (32 KB) stays in L1/L2 while A's blocks pass; C sums the chunks in float32.
constexpr int kChunkPairs = 512;

// At least n elements, never fewer: the scratch of one call's shape is not zero-filled again when a smaller
// call came between (resize up value-initializes: megabytes of memset a training step).
template <typename V>
void grow(V& v, std::size_t n) {
  if (v.size() < n) v.resize(n);
}

// op(X)'s rows [first, first + count) as [pairs][width] words, each (k = 2p) | (k = 2p + 1) << 16 in bf16
// rounded to nearest even by vcvtne2ps2bf16 (a NaN stays a NaN), rows past count and k past K zero.
// X is row-major, [rows, K] (k contiguous) or, transposed, [K, rows] (rows contiguous).
struct Operand {
  const float* x;
  int ld;
  bool trans;
  int K;
  // The same operand from k0 on, kn of its k.
  Operand chunk(int k0, int kn) const {
    return {trans ? x + static_cast<std::size_t>(k0) * ld : x + k0, ld, trans, kn};
  }
  void pack(int first, int count, int width, std::uint32_t* out) const {
    if (trans) pack_by_pair(first, count, width, out);
    else pack_by_row(first, count, width, out);
  }

 private:
  // Rows contiguous: k = 2p and 2p + 1 are two rows of X; 16 of op(X)'s rows at once, interleaved.
  CHOR_AVX512_BF16 void pack_by_pair(int first, int count, int width, std::uint32_t* out) const {
    for (int p = 0; p < (K + 1) / 2; ++p) {
      const float* lo = x + static_cast<std::size_t>(2 * p) * ld + first;
      const bool has_hi = 2 * p + 1 < K;
      for (int r = 0; r < width; r += 16) {
        const __mmask16 m = lanes(count - r);
        const __m512 h = has_hi ? _mm512_maskz_loadu_ps(m, lo + ld + r) : _mm512_setzero_ps();
        _mm512_mask_storeu_epi32(out + static_cast<std::size_t>(p) * width + r, lanes(width - r),
                                 interleaved_pairs(_mm512_maskz_loadu_ps(m, lo + r), h));
      }
    }
  }

  // k contiguous: each row's 32 floats become 16 words at once, then turned [pair][row] through L1.
  CHOR_AVX512_BF16 void pack_by_row(int first, int count, int width, std::uint32_t* out) const {
    std::uint32_t words[kCols][16];
    const int pairs = (K + 1) / 2;
    for (int p0 = 0; p0 < pairs; p0 += 16) {
      const int left = K - 2 * p0;
      for (int r = 0; r < width; ++r) {
        if (r < count) floats_to_pairs(x + static_cast<std::size_t>(first + r) * ld + 2 * p0, std::min(32, left), words[r]);
        else std::fill(words[r], words[r] + 16, 0u);
      }
      for (int p = 0; p < std::min(16, pairs - p0); ++p) {
        std::uint32_t* to = out + static_cast<std::size_t>(p0 + p) * width;
        for (int r = 0; r < width; ++r) to[r] = words[r][p];
      }
    }
  }
};

// C's tile (rows x cols of it, at most kRows x kCols) = alpha * a b + beta * C.
CHOR_AVX512_BF16 void tile(const std::uint32_t* a, const std::uint16_t* b, int pairs, float* C, int ldc, int rows,
                           int cols, float alpha, float beta) {
  __m512 acc[kRows][2];
  for (int r = 0; r < kRows; ++r) acc[r][0] = acc[r][1] = _mm512_setzero_ps();
  for (int p = 0; p < pairs; ++p) {
    const std::uint16_t* bp = b + static_cast<std::size_t>(p) * kPairCols;
    const __m512bh b0 = reinterpret_cast<__m512bh>(_mm512_loadu_si512(bp));
    const __m512bh b1 = reinterpret_cast<__m512bh>(_mm512_loadu_si512(bp + 32));
    const std::uint32_t* ap = a + static_cast<std::size_t>(p) * kRows;
#pragma GCC unroll 12
    for (int r = 0; r < kRows; ++r) {
      const __m512bh av = reinterpret_cast<__m512bh>(_mm512_set1_epi32(static_cast<int>(ap[r])));
      acc[r][0] = _mm512_dpbf16_ps(acc[r][0], av, b0);
      acc[r][1] = _mm512_dpbf16_ps(acc[r][1], av, b1);
    }
  }
  const __mmask16 mask[2] = {lanes(cols), lanes(cols - 16)};
  const __m512 va = _mm512_set1_ps(alpha), vb = _mm512_set1_ps(beta);
  for (int r = 0; r < rows; ++r)
    for (int h = 0; h < 2; ++h) {
      if (cols <= 16 * h) break;
      float* c = C + static_cast<std::size_t>(r) * ldc + 16 * h;
      __m512 v = _mm512_mul_ps(va, acc[r][h]);
      if (beta != 0.0f) v = _mm512_fmadd_ps(vb, _mm512_maskz_loadu_ps(mask[h], c), v);
      _mm512_mask_storeu_ps(c, mask[h], v);
    }
}

void scale(int M, int N, float beta, float* C, int ldc) {
  for (int r = 0; r < M; ++r)
    for (int c = 0; c < N; ++c) {
      float& v = C[static_cast<std::size_t>(r) * ldc + c];
      v = beta == 0.0f ? 0.0f : beta * v;
    }
}

}  // namespace

bool gemm_bf16_available() { return kernels::bf16_available(); }

void gemm_bf16(bool trans_a, bool trans_b, int M, int N, int K, float alpha, const float* A, int lda,
               const float* B, int ldb, float beta, float* C, int ldc) {
  if (!gemm_bf16_available()) throw std::runtime_error("bfloat16 products need a CPU with AVX512_BF16");
  if (M <= 0 || N <= 0) return;
  if (K <= 0) return scale(M, N, beta, C, ldc);
  const int blocks = (M + kRows - 1) / kRows, panels = (N + kCols - 1) / kCols;
  const int pairs = std::min((K + 1) / 2, kChunkPairs);
  const std::size_t block_words = static_cast<std::size_t>(pairs) * kRows;
  const std::size_t panel_words = static_cast<std::size_t>(pairs) * kCols;
  // Scratch kept between calls (a training step makes dozens): no page faults after the first.
  static thread_local std::vector<std::uint32_t> packed_a, packed_b;
  grow(packed_a, block_words * blocks);
  grow(packed_b, panel_words * panels);
  std::uint32_t* pa = packed_a.data();  // the caller's thread_local scratch: the team's threads share it
  std::uint32_t* pb = packed_b.data();
  // op(B)'s columns are op(B)^T's rows: B's rows when B is transposed.
  const Operand a_all{A, lda, trans_a, K}, b_all{B, ldb, !trans_b, K};
  const bool threaded = 2.0 * M * N * K > 4e6;
#pragma omp parallel if (threaded)
  for (int k0 = 0; k0 < K; k0 += 2 * kChunkPairs) {
    const int kn = std::min(K - k0, 2 * kChunkPairs), np = (kn + 1) / 2;
    const Operand a = a_all.chunk(k0, kn), b = b_all.chunk(k0, kn);
    const float scale_c = k0 == 0 ? beta : 1.0f;  // later chunks add onto the first's sums
#pragma omp for schedule(static) nowait
    for (int i = 0; i < blocks; ++i) a.pack(i * kRows, std::min(kRows, M - i * kRows), kRows, pa + i * block_words);
#pragma omp for schedule(static)
    for (int j = 0; j < panels; ++j) b.pack(j * kCols, std::min(kCols, N - j * kCols), kCols, pb + j * panel_words);
    // Panel-major: a thread's tiles share a B panel (held in L2) while A's blocks stream past.
#pragma omp for collapse(2) schedule(static)
    for (int j = 0; j < panels; ++j)
      for (int i = 0; i < blocks; ++i)
        tile(pa + i * block_words, reinterpret_cast<const std::uint16_t*>(pb + j * panel_words), np,
             C + static_cast<std::size_t>(i) * kRows * ldc + j * kCols, ldc, std::min(kRows, M - i * kRows),
             std::min(kCols, N - j * kCols), alpha, scale_c);
  }
}

}  // namespace chor::nn
