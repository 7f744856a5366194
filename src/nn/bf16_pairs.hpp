// The bfloat16 pieces the bf16 time loops and the bf16 GEMM share
// (lstm_kernels_bf16.cpp, gemm_bf16.cpp): the target attribute, lane masks,
// and floats rounded to bf16 pairs, one 32-bit word (k = 2p) | (k = 2p + 1)
// << 16 each, as vdpbf16ps reads them. vcvtne2ps2bf16 rounds to nearest even
// and keeps a NaN a NaN. Private to src/nn: include it only from those files.
#pragma once
#include <immintrin.h>

#include <cstdint>

#define CHOR_AVX512_BF16 __attribute__((target("avx512f,avx512dq,avx512bw,avx512bf16,fma")))

namespace chor::nn {
namespace {

// The first n of 16 lanes (none for n <= 0).
inline __mmask16 lanes(int n) { return n >= 16 ? 0xFFFF : n <= 0 ? 0 : static_cast<__mmask16>((1u << n) - 1); }

// x[0, n) as (n + 1) / 2 pair words, an odd n padded with a zero; 32 floats at a time.
CHOR_AVX512_BF16 inline void floats_to_pairs(const float* x, int n, std::uint32_t* out) {
  for (int k = 0; k < n; k += 32) {
    const int left = n - k;
    const __m512 lo = _mm512_maskz_loadu_ps(lanes(left), x + k);
    const __m512 hi = _mm512_maskz_loadu_ps(lanes(left - 16), x + k + 16);
    _mm512_mask_storeu_epi32(out + k / 2, lanes((left + 1) / 2), reinterpret_cast<__m512i>(_mm512_cvtne2ps_pbh(hi, lo)));
  }
}

// Sixteen lanes of two rows as pair words: word u = lo[u] | hi[u] << 16 (k = 2p and 2p + 1 stored as rows).
CHOR_AVX512_BF16 inline __m512i interleaved_pairs(__m512 lo, __m512 hi) {
  const __m512i interleave = _mm512_set_epi16(31, 15, 30, 14, 29, 13, 28, 12, 27, 11, 26, 10, 25, 9, 24, 8, 23, 7, 22, 6,
                                              21, 5, 20, 4, 19, 3, 18, 2, 17, 1, 16, 0);
  return _mm512_permutexvar_epi16(interleave, reinterpret_cast<__m512i>(_mm512_cvtne2ps_pbh(hi, lo)));
}

}  // namespace
}  // namespace chor::nn
