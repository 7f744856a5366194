// The bfloat16 time loops (AVX512_BF16): products of bf16 pairs summed in
// float32, the weights rounded once when packed. The forward loop serves
// inference (weights packed once) and mixed-precision training (packed each
// pass); the backward loop, training.
#include "nn/lstm_kernels.hpp"

#include <cstdint>
#include <cstring>
#include <utility>
#include <vector>

#include "nn/bf16_pairs.hpp"
#include "nn/simd.hpp"

namespace chor::nn::kernels {


bool bf16_available() {
  static const bool cpu = __builtin_cpu_supports("avx512bf16");
  return cpu && available();
}

namespace {

// Rows [first, last) of x [rows, K] as pairs, (K + 1) / 2 words a row.
void rows_to_pairs(const float* x, int first, int last, int K, std::uint32_t* out) {
  const int pairs = (K + 1) / 2;
  for (int r = first; r < last; ++r)
    floats_to_pairs(x + static_cast<std::size_t>(r) * K, K, out + static_cast<std::size_t>(r) * pairs);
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

// dh[r, 16 Z units from `unit`] = sum over gate rows n of dg[r, n] W_hh[n, unit...], in pairs of n:
// dg as bf16 pair words [R][2H], W_hh's columns per block as [2H][16][2] bf16.
template <int R, int Z>
CHOR_AVX512_BF16 void backward_dh_tile_bf16(const std::uint16_t* blocks, int H, const std::uint32_t* dg, float* dh,
                                            int unit) {
  const int pairs = 2 * H;
  const std::size_t block_size = static_cast<std::size_t>(pairs) * 2 * kBlock;
  __m512 acc[R][Z];
  zero_tile(acc);
  for (int p = 0; p < pairs; ++p) {
    __m512bh wz[Z];
#pragma GCC unroll 2
    for (int z = 0; z < Z; ++z)
      wz[z] = reinterpret_cast<__m512bh>(_mm512_loadu_si512(blocks + z * block_size + static_cast<std::size_t>(p) * 32));
#pragma GCC unroll 16
    for (int r = 0; r < R; ++r) {
      const __m512bh d = reinterpret_cast<__m512bh>(_mm512_set1_epi32(static_cast<int>(dg[static_cast<std::size_t>(r) * pairs + p])));
#pragma GCC unroll 2
      for (int z = 0; z < Z; ++z) acc[r][z] = _mm512_dpbf16_ps(acc[r][z], d, wz[z]);
    }
  }
  store_tile(acc, H, dh, unit);
}

constexpr int kBackwardRowsBf16 = 12;  // 12 x 2 accumulators + 2 weights + 1 broadcast

using BackwardTileBf16 = void (*)(const std::uint16_t*, int, const std::uint32_t*, float*, int);
template <int Z, int... R>
constexpr BackwardTileBf16 backward_tile_bf16_of(int rows, std::integer_sequence<int, R...>) {
  BackwardTileBf16 table[] = {backward_dh_tile_bf16<R + 1, Z>...};
  return table[rows - 1];
}

// dh for units [u0, u1) of every row from the step's dg pairs, in strips of 32 units (16 for an odd last block).
void backward_dh_bf16(const std::uint16_t* packed_t, int B, int H, int u0, int u1, const std::uint32_t* dg, float* dh) {
  const std::size_t block_size = static_cast<std::size_t>(4) * H * kBlock;
  const RowTiles tiles(B, kBackwardRowsBf16);
  for (int u = u0; u < u1; u += 2 * kBlock) {
    const bool pair = u + 2 * kBlock <= u1;
    const std::uint16_t* blocks = packed_t + static_cast<std::size_t>(u / kBlock) * block_size;
    for (int i = 0; i < tiles.count; ++i) {
      const int r = tiles.begin(i), rows = tiles.begin(i + 1) - r;
      const auto rows_seq = std::make_integer_sequence<int, kBackwardRowsBf16>{};
      const BackwardTileBf16 bt = pair ? backward_tile_bf16_of<2>(rows, rows_seq) : backward_tile_bf16_of<1>(rows, rows_seq);
      bt(blocks, H, dg + static_cast<std::size_t>(r) * 2 * H, dh + static_cast<std::size_t>(r) * H, u);
    }
  }
}

}  // namespace

std::size_t packed_recurrent_bf16_size(int H) { return static_cast<std::size_t>(4) * H * H; }

namespace {

// Block b of pack_recurrent_bf16: rows 2p and 2p + 1 of its 16 columns, interleaved ([lo u, hi u] per unit).
CHOR_AVX512_BF16 void pack_recurrent_block_bf16(const float* w_hh, int H, int b, std::uint16_t* packed) {
  for (int p = 0; p < 2 * H; ++p) {
    const float* lo = w_hh + static_cast<std::size_t>(2 * p) * H + b * kBlock;
    _mm512_storeu_si512(packed + (static_cast<std::size_t>(b) * 2 * H + p) * 2 * kBlock,
                        interleaved_pairs(_mm512_loadu_ps(lo), _mm512_loadu_ps(lo + H)));
  }
}

}  // namespace

// The OpenMP loop outside any target attribute: clang outlines a parallel region without its function's.
void pack_recurrent_bf16(const float* w_hh, int H, std::uint16_t* packed) {
#pragma omp parallel for schedule(static)
  for (int b = 0; b < H / kBlock; ++b) pack_recurrent_block_bf16(w_hh, H, b, packed);
}

void backward_steps_bf16(const LstmWeights<const float>& w, const std::uint16_t* packed_t, int H,
                         const LstmActivations<float>& acts, const float* dy, float* dh, float* dc, float* dgates,
                         LstmWeights<float>& grads, std::vector<std::uint32_t>& pairs) {
  const int B = acts.batch;
  const std::size_t G = 4 * static_cast<std::size_t>(H);
  // Each step's dg as bf16 pairs, shared by the threads; two buffers, so that step t - 1's cells write theirs
  // while another thread still reads step t's.
  const std::size_t step_pairs = static_cast<std::size_t>(B) * 2 * H;
  pairs.resize(2 * step_pairs);
  auto dgp = [&](int t) { return pairs.data() + (t & 1) * step_pairs; };
  auto cell = [&](int t, int u0, int u1) {
    cell_backward_at(t, u0, u1, w, acts, dy, dh, dc, dgates, grads);
    const float* dg = dgates + t * B * G;
    for (int b = 0; b < B; ++b)  // my units of each gate, as pairs for the next product
      for (int q = 0; q < 4; ++q) floats_to_pairs(dg + b * G + q * H + u0, u1 - u0, dgp(t) + (b * G + q * H + u0) / 2);
  };
  backward_time_loop(acts.steps, H, threads_for(8.0 * B * H * H, (H / kBlock + 1) / 2), cell,
                     [&](int t, int u0, int u1) { backward_dh_bf16(packed_t, B, H, u0, u1, dgp(t), dh); });
}

std::size_t packed_bf16_size(int K, int H) { return static_cast<std::size_t>(4) * H * 2 * ((K + 1) / 2); }

void pack_bf16(const float* w, int K, int H, std::uint16_t* packed) {
  const int blocks = H / kBlock, pairs = (K + 1) / 2;
#pragma omp parallel for schedule(static)
  for (int b = 0; b < blocks; ++b)
    for (int q = 0; q < 4; ++q)
      for (int p0 = 0; p0 < pairs; p0 += kBlock) {
        // 16 units' rows, 16 pairs each, converted at once; then each pair's 16 words where the kernel reads them.
        std::uint32_t words[kBlock][kBlock];
        const int n = std::min(kBlock, pairs - p0);
        for (int u = 0; u < kBlock; ++u)
          floats_to_pairs(w + (static_cast<std::size_t>(q) * H + b * kBlock + u) * K + 2 * p0, std::min(2 * kBlock, K - 2 * p0),
                          words[u]);
        for (int p = 0; p < n; ++p) {
          std::uint16_t* out = packed + (static_cast<std::size_t>(b) * pairs + p0 + p) * 128 + q * 32;
          for (int u = 0; u < kBlock; ++u) std::memcpy(out + 2 * u, &words[u][p], sizeof(std::uint32_t));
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
      const Slice rows = slice_of(B, id, team);  // each thread converts a share of the step's inputs
      rows_to_pairs(x + static_cast<std::size_t>(t) * B * input, rows.begin, rows.end, input, xp);
      rows_to_pairs(acts.hidden.data() + t * frame, rows.begin, rows.end, H, hp);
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

