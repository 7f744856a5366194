// bfloat16 GEMM: op(A) packed as blocks of 12 rows, op(B) as panels of 32
// columns, both as bf16 pairs along K (the k and k + 1 vdpbf16ps multiplies
// in one 32-bit lane); each tile of C, 12 x 32, sums in 24 zmm registers.
// Packing converts with vector instructions first, in whichever layout the
// operand's memory gives contiguously, then copies words into the blocks.
#include "nn/gemm_bf16.hpp"

#include <immintrin.h>
#include <omp.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <vector>

#include "nn/lstm_kernels.hpp"

namespace chor::nn {

namespace {

#define CHOR_AVX512_BF16 __attribute__((target("avx512f,avx512dq,avx512bw,avx512bf16,fma")))

constexpr int kRows = 12;  // rows of a tile: one broadcast of A each
constexpr int kCols = 32;  // columns of a tile: two zmm of B
constexpr int kPairCols = 2 * kCols;  // bf16 values of a packed B panel per pair of k

// The first `cols` of 16 lanes (none for cols <= 0).
__mmask16 columns_mask(int cols) {
  return cols >= 16 ? 0xFFFF : cols <= 0 ? 0 : static_cast<__mmask16>((1u << cols) - 1);
}

// Stage one of packing, vectorized: op(X) (rows x K) as bf16 pairs along K, one 32-bit word
// (k = 2p) | (k = 2p + 1) << 16 each, K padded to even with zero. Where X holds op(X)'s rows
// (k contiguous), words [row][p]; where it holds op(X)'s columns (rows contiguous), words [p][row].
// vcvtneps2bf16 rounds to nearest even and keeps a NaN a NaN.
CHOR_AVX512_BF16 void row_pairs(const float* x, int ld, int rows, int K, std::uint32_t* out) {
  const int pairs = (K + 1) / 2;
  for (int r = 0; r < rows; ++r) {
    const float* row = x + static_cast<std::size_t>(r) * ld;
    std::uint32_t* words = out + static_cast<std::size_t>(r) * pairs;
    for (int k = 0; k < K; k += 32) {
      const int left = K - k;
      const __m512 lo = _mm512_maskz_loadu_ps(columns_mask(left), row + k);
      const __m512 hi = _mm512_maskz_loadu_ps(columns_mask(left - 16), row + k + 16);
      const __m512i both = reinterpret_cast<__m512i>(_mm512_cvtne2ps_pbh(hi, lo));
      _mm512_mask_storeu_epi32(words + k / 2, columns_mask((left + 1) / 2), both);
    }
  }
}

CHOR_AVX512_BF16 void pair_rows(const float* x, int ld, int rows, int K, std::uint32_t* out) {
  const int pairs = (K + 1) / 2;
  const __m512i interleave = _mm512_set_epi16(31, 15, 30, 14, 29, 13, 28, 12, 27, 11, 26, 10, 25, 9, 24, 8, 23, 7, 22, 6,
                                              21, 5, 20, 4, 19, 3, 18, 2, 17, 1, 16, 0);
  for (int p = 0; p < pairs; ++p) {
    const float* lo_row = x + static_cast<std::size_t>(2 * p) * ld;
    const float* hi_row = 2 * p + 1 < K ? lo_row + ld : nullptr;
    std::uint32_t* words = out + static_cast<std::size_t>(p) * rows;
    for (int r = 0; r < rows; r += 16) {
      const __mmask16 m = columns_mask(rows - r);
      const __m512 lo = _mm512_maskz_loadu_ps(m, lo_row + r);
      const __m512 hi = hi_row ? _mm512_maskz_loadu_ps(m, hi_row + r) : _mm512_setzero_ps();
      // [lo 0..15 | hi 0..15] as bf16, then interleaved: lo r, hi r in word r.
      const __m512i both = reinterpret_cast<__m512i>(_mm512_cvtne2ps_pbh(hi, lo));
      _mm512_mask_storeu_epi32(words + r, m, _mm512_permutexvar_epi16(interleave, both));
    }
  }
}

// op(X) of a row-major X stored [rows, K], or transposed [K, rows], as pair words; `by_pair` says which
// layout stage one gave: [p][rows] (true) or [rows][p].
struct Words {
  std::vector<std::uint32_t> words;
  int rows = 0, pairs = 0;
  bool by_pair = false;
  void make(const float* x, int ld, bool trans, int rows_, int K) {
    rows = rows_, pairs = (K + 1) / 2, by_pair = trans;
    words.resize(static_cast<std::size_t>(rows) * pairs);
    if (trans) pair_rows(x, ld, rows, K, words.data());
    else row_pairs(x, ld, rows, K, words.data());
  }
  // Stage two: rows [first, first + count) (count at most `width`, the rest zero) as [pairs][width].
  void pack(int first, int count, int width, std::uint32_t* out) const {
    for (int p = 0; p < pairs; ++p) {
      std::uint32_t* to = out + static_cast<std::size_t>(p) * width;
      if (by_pair) {
        std::memcpy(to, words.data() + static_cast<std::size_t>(p) * rows + first, sizeof(std::uint32_t) * count);
      } else {
        for (int r = 0; r < count; ++r) to[r] = words[static_cast<std::size_t>(first + r) * pairs + p];
      }
      std::memset(to + count, 0, sizeof(std::uint32_t) * (width - count));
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
  const __mmask16 mask[2] = {columns_mask(cols), columns_mask(cols - 16)};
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
  const int pairs = (K + 1) / 2, blocks = (M + kRows - 1) / kRows, panels = (N + kCols - 1) / kCols;
  const std::size_t block_words = static_cast<std::size_t>(pairs) * kRows;
  const std::size_t panel_values = static_cast<std::size_t>(pairs) * kPairCols;
  // Scratch kept between calls (a training step makes dozens): no page faults after the first.
  static thread_local Words words_a, words_b;
  static thread_local std::vector<std::uint32_t> packed_a, packed_b;
  packed_a.resize(block_words * blocks);
  packed_b.resize(panel_values / 2 * panels);
  std::uint32_t* pa = packed_a.data();
  std::uint32_t* pb = packed_b.data();
  Words& a = words_a;  // the caller's thread_local scratch, by reference: the team's threads share it
  Words& b = words_b;
  const bool threaded = 2.0 * M * N * K > 4e6;
#pragma omp parallel if (threaded)
  {
    // op(B)'s columns are B's rows when B is transposed.
#pragma omp sections
    {
#pragma omp section
      a.make(A, lda, trans_a, M, K);
#pragma omp section
      b.make(B, ldb, !trans_b, N, K);
    }
#pragma omp for schedule(static) nowait
    for (int i = 0; i < blocks; ++i) a.pack(i * kRows, std::min(kRows, M - i * kRows), kRows, pa + i * block_words);
#pragma omp for schedule(static)
    for (int j = 0; j < panels; ++j)
      b.pack(j * kCols, std::min(kCols, N - j * kCols), kCols, pb + j * panel_values / 2);
    // Panel-major: a thread's tiles share a B panel (held in L2) while A's blocks stream past.
#pragma omp for collapse(2) schedule(static)
    for (int j = 0; j < panels; ++j)
      for (int i = 0; i < blocks; ++i)
        tile(pa + i * block_words, reinterpret_cast<const std::uint16_t*>(pb + j * panel_values / 2), pairs,
             C + static_cast<std::size_t>(i) * kRows * ldc + j * kCols, ldc, std::min(kRows, M - i * kRows),
             std::min(kCols, N - j * kCols), alpha, beta);
  }
}

}  // namespace chor::nn
