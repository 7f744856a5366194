// The bfloat16 forward loop (AVX512_BF16): products of bf16 pairs summed in
// float32, the weights rounded once when packed. An inference option.
#include "nn/lstm_kernels.hpp"

#include <cstdint>
#include <cstring>
#include <utility>
#include <vector>

#include "nn/simd.hpp"

namespace chor::nn::kernels {

#define CHOR_AVX512_BF16 __attribute__((target("avx512f,avx512dq,avx512bf16,fma")))

bool bf16_available() {
  static const bool cpu = __builtin_cpu_supports("avx512bf16");
  return cpu && available();
}

namespace {

// Round to nearest even: the upper half of the float's bits, inputs finite.
std::uint16_t to_bf16(float v) {
  std::uint32_t bits;
  std::memcpy(&bits, &v, sizeof bits);
  bits += 0x7FFF + ((bits >> 16) & 1);
  return static_cast<std::uint16_t>(bits >> 16);
}

// Rows of x [rows, K] as bf16 pairs (k even, k + 1) in one 32-bit word each,
// K padded to even with a zero.
void to_bf16_pairs(const float* x, int rows, int K, std::uint32_t* out) {
  const int pairs = (K + 1) / 2;
  for (int r = 0; r < rows; ++r)
    for (int p = 0; p < pairs; ++p) {
      const float lo = x[static_cast<std::size_t>(r) * K + 2 * p];
      const float hi = 2 * p + 1 < K ? x[static_cast<std::size_t>(r) * K + 2 * p + 1] : 0.0f;
      out[static_cast<std::size_t>(r) * pairs + p] = to_bf16(lo) | (static_cast<std::uint32_t>(to_bf16(hi)) << 16);
    }
}

// acc[r] += x[r] (bf16 pairs) times a panel [K/2][4 gates][16 units][2]:
// each dpbf16 takes two k at once, products in float32.
template <int R>
CHOR_AVX512_BF16 inline void accumulate_panel_bf16(__m512 (&acc)[R][4], const std::uint16_t* panel, int pairs,
                                                   const std::uint32_t* x, std::size_t ldx) {
  for (int p = 0; p < pairs; ++p) {
    const std::uint16_t* wp = panel + static_cast<std::size_t>(p) * 128;
    if constexpr (R <= 2)
#pragma GCC unroll 4
      for (int l = 0; l < 4; ++l) _mm_prefetch(reinterpret_cast<const char*>(wp + 2 * kPrefetchAhead + 32 * l), _MM_HINT_T0);
    __m512bh wq[4];
    for (int q = 0; q < 4; ++q) wq[q] = reinterpret_cast<__m512bh>(_mm512_loadu_si512(wp + 32 * q));
#pragma GCC unroll 16
    for (int r = 0; r < R; ++r) {
      const __m512bh xb = reinterpret_cast<__m512bh>(_mm512_set1_epi32(static_cast<int>(x[r * ldx + p])));
#pragma GCC unroll 4
      for (int q = 0; q < 4; ++q) acc[r][q] = _mm512_dpbf16_ps(acc[r][q], xb, wq[q]);
    }
  }
}

template <int R>
CHOR_AVX512_BF16 void forward_tile_bf16(const std::uint16_t* panel_hh, const std::uint16_t* panel_ih, int input,
                                        const std::uint32_t* x, const std::uint32_t* h_prev, int H, float* g,
                                        const LstmWeights<const float>& w, const float* c_prev, float* c, float* tc,
                                        float* h, int unit) {
  __m512 acc[R][4];
  for (int r = 0; r < R; ++r)
    for (int q = 0; q < 4; ++q) acc[r][q] = _mm512_loadu_ps(w.bias + q * H + unit);
  accumulate_panel_bf16<R>(acc, panel_ih, (input + 1) / 2, x, (input + 1) / 2);
  accumulate_panel_bf16<R>(acc, panel_hh, H / 2, h_prev, H / 2);
  cell_update<R>(acc, H, g, w, c_prev, c, tc, h, unit);
}

using ForwardTileBf16 = void (*)(const std::uint16_t*, const std::uint16_t*, int, const std::uint32_t*,
                                 const std::uint32_t*, int, float*, const LstmWeights<const float>&, const float*, float*,
                                 float*, float*, int);
template <int... R>
constexpr ForwardTileBf16 forward_tile_bf16_of(int rows, std::integer_sequence<int, R...>) {
  ForwardTileBf16 table[] = {forward_tile_bf16<R + 1>...};
  return table[rows - 1];
}

}  // namespace

std::size_t packed_bf16_size(int K, int H) { return static_cast<std::size_t>(4) * H * 2 * ((K + 1) / 2); }

void pack_bf16(const float* w, int K, int H, std::uint16_t* packed) {
  const int blocks = H / kBlock, pairs = (K + 1) / 2;
#pragma omp parallel for schedule(static)
  for (int b = 0; b < blocks; ++b)
    for (int q = 0; q < 4; ++q)
      for (int u = 0; u < kBlock; ++u) {
        const float* row = w + (static_cast<std::size_t>(q) * H + b * kBlock + u) * K;
        std::uint16_t* out = packed + static_cast<std::size_t>(b) * pairs * 128 + q * 32 + u * 2;
        for (int p = 0; p < pairs; ++p) {
          out[p * 128] = to_bf16(row[2 * p]);
          out[p * 128 + 1] = 2 * p + 1 < K ? to_bf16(row[2 * p + 1]) : 0;
        }
      }
}

void forward_steps_bf16(const LstmWeights<const float>& w, const std::uint16_t* packed_hh, const std::uint16_t* packed_ih,
                        int input, int H, LstmActivations<float>& acts, const float* x,
                        std::vector<std::uint32_t>& pairs) {
  const int T = acts.steps, B = acts.batch, blocks = H / kBlock;
  const int in_pairs = (input + 1) / 2, h_pairs = H / 2;
  const std::size_t frame = static_cast<std::size_t>(B) * H, G = 4 * static_cast<std::size_t>(H);
  const int threads = threads_for(8.0 * B * H * (H + input), blocks);
  // The step's inputs as bf16 pairs, shared by the threads.
  pairs.resize(static_cast<std::size_t>(B) * (in_pairs + h_pairs));
  std::uint32_t* xp = pairs.data();
  std::uint32_t* hp = pairs.data() + static_cast<std::size_t>(B) * in_pairs;
  StepBarrier barrier;
#pragma omp parallel num_threads(threads)
  {
#pragma omp single
    barrier.set_threads(omp_get_num_threads());
    const int id = omp_get_thread_num(), team = omp_get_num_threads();
    const Slice mine = slice_of(blocks, id, team);
    for (int t = 0; t < T; ++t) {
      if (id == 0) {
        to_bf16_pairs(x + static_cast<std::size_t>(t) * B * input, B, input, xp);
        to_bf16_pairs(acts.hidden.data() + t * frame, B, H, hp);
      }
      barrier.wait();
      float* g = acts.gates.data() + t * B * G;
      const float* c_prev = acts.cell.data() + t * frame;
      float* c = acts.cell.data() + (t + 1) * frame;
      float* h = acts.hidden.data() + (t + 1) * frame;
      float* tc = acts.tanh_c.data() + t * frame;
      const RowTiles tiles(B, kForwardRows);
      for (int p = mine.begin; p < mine.end; ++p) {
        const std::uint16_t* panel_hh = packed_hh + static_cast<std::size_t>(p) * h_pairs * 128;
        const std::uint16_t* panel_ih = packed_ih + static_cast<std::size_t>(p) * in_pairs * 128;
        for (int i = 0; i < tiles.count; ++i) {
          const int r = tiles.begin(i), rows = tiles.begin(i + 1) - r;
          const std::size_t at = static_cast<std::size_t>(r) * H;
          forward_tile_bf16_of(rows, std::make_integer_sequence<int, kForwardRows>{})(
              panel_hh, panel_ih, input, xp + static_cast<std::size_t>(r) * in_pairs,
              hp + static_cast<std::size_t>(r) * h_pairs, H, g + r * G, w, c_prev + at, c + at, tc + at, h + at,
              p * kBlock);
        }
      }
      barrier.wait();
    }
  }
}

}  // namespace chor::nn::kernels

