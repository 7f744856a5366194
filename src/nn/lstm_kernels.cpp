#include "nn/lstm_kernels.hpp"

#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <string_view>
#include <utility>
#include <vector>

#include "nn/simd.hpp"

namespace chor::nn::kernels {

namespace {

// CHOR_KERNELS=0 in the environment selects the BLAS path (for comparisons).
bool enabled_by_environment() {
  const char* v = std::getenv("CHOR_KERNELS");
  return !(v && std::string_view(v) == "0");
}
std::atomic<bool> enabled{enabled_by_environment()};

// ---------------------------------------------------------------- forward

// acc[r] += x[r, 0..K) times a panel [K][4 gates][16 units]. With one or two
// rows, odd k go to a second set of accumulators: a single chain per register
// would wait on the FMA latency at every k. The panels are prefetched
// kPrefetchAhead floats ahead (simd.hpp).
template <int R>
CHOR_AVX512 inline void accumulate_panel(__m512 (&acc)[R][4], const float* panel, int K, const float* x,
                                         std::size_t ldx) {
  constexpr int kSets = R <= 2 ? 2 : 1;
  __m512 more[R][4];
  if constexpr (kSets == 2)
    for (int r = 0; r < R; ++r)
      for (int q = 0; q < 4; ++q) more[r][q] = _mm512_setzero_ps();
  int k = 0;
  if constexpr (kSets == 2) {
    for (; k + 1 < K; k += 2) {
      const float* wk = panel + static_cast<std::size_t>(k) * 64;
#pragma GCC unroll 8
      for (int l = 0; l < 8; ++l) _mm_prefetch(reinterpret_cast<const char*>(wk + kPrefetchAhead + 16 * l), _MM_HINT_T0);
#pragma GCC unroll 2
      for (int r = 0; r < R; ++r) {
        const __m512 a = _mm512_set1_ps(x[r * ldx + k]), b = _mm512_set1_ps(x[r * ldx + k + 1]);
#pragma GCC unroll 4
        for (int q = 0; q < 4; ++q) {
          acc[r][q] = _mm512_fmadd_ps(a, _mm512_loadu_ps(wk + 16 * q), acc[r][q]);
          more[r][q] = _mm512_fmadd_ps(b, _mm512_loadu_ps(wk + 64 + 16 * q), more[r][q]);
        }
      }
    }
  }
  for (; k < K; ++k) {
    const float* wk = panel + static_cast<std::size_t>(k) * 64;
    const __m512 w0 = _mm512_loadu_ps(wk), w1 = _mm512_loadu_ps(wk + 16), w2 = _mm512_loadu_ps(wk + 32),
                 w3 = _mm512_loadu_ps(wk + 48);
#pragma GCC unroll 16
    for (int r = 0; r < R; ++r) {
      const __m512 xb = _mm512_set1_ps(x[r * ldx + k]);
      acc[r][0] = _mm512_fmadd_ps(xb, w0, acc[r][0]);
      acc[r][1] = _mm512_fmadd_ps(xb, w1, acc[r][1]);
      acc[r][2] = _mm512_fmadd_ps(xb, w2, acc[r][2]);
      acc[r][3] = _mm512_fmadd_ps(xb, w3, acc[r][3]);
    }
  }
  if constexpr (kSets == 2)
    for (int r = 0; r < R; ++r)
      for (int q = 0; q < 4; ++q) acc[r][q] = _mm512_add_ps(acc[r][q], more[r][q]);
}

// R batch rows x 16 units x 4 gates: the recurrent product added to the input
// projections in g (or, with an input panel, the input product added to the
// bias), then the cell update, all in registers.
template <int R>
CHOR_AVX512 void forward_tile(const float* panel, const float* input_panel, int input, const float* x, int H,
                              const float* h_prev, float* g, const LstmWeights<const float>& w, const float* c_prev,
                              float* c, float* tc, float* h, int unit) {
  const std::size_t G = 4 * static_cast<std::size_t>(H);
  __m512 acc[R][4];
  for (int r = 0; r < R; ++r)
    for (int q = 0; q < 4; ++q)
      acc[r][q] = input_panel ? _mm512_loadu_ps(w.bias + q * H + unit) : _mm512_loadu_ps(g + r * G + q * H + unit);
  if (input_panel) accumulate_panel<R>(acc, input_panel, input, x, input);
  accumulate_panel<R>(acc, panel, H, h_prev, H);
  cell_update<R>(acc, H, g, w, c_prev, c, tc, h, unit);
}

using ForwardTile = void (*)(const float*, const float*, int, const float*, int, const float*, float*,
                             const LstmWeights<const float>&, const float*, float*, float*, float*, int);
template <int... R>
constexpr ForwardTile forward_tile_of(int rows, std::integer_sequence<int, R...>) {
  ForwardTile table[] = {forward_tile<R + 1>...};
  return table[rows - 1];
}

}  // namespace

bool available() {
  static const bool cpu = __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq") &&
                          __builtin_cpu_supports("fma");
  return cpu && enabled.load(std::memory_order_relaxed);
}

void set_enabled(bool on) { enabled.store(on, std::memory_order_relaxed); }

bool applies(int hidden) { return available() && hidden % kBlock == 0; }

std::size_t packed_size(int H) { return static_cast<std::size_t>(8) * H * H; }

namespace {

// Block p of a [4H, K] weight in the forward layout [K][4 gates][16 units],
// copied in 16 x 16 tiles so that both sides stay in cache lines.
void pack_forward_block(const float* w, int K, int H, int p, float* out) {
  for (int k0 = 0; k0 < K; k0 += kBlock) {
    const int k1 = std::min(K, k0 + kBlock);
    for (int q = 0; q < 4; ++q)
      for (int u = 0; u < kBlock; ++u) {
        const float* row = w + (static_cast<std::size_t>(q) * H + p * kBlock + u) * K;
        for (int k = k0; k < k1; ++k) out[static_cast<std::size_t>(k) * 64 + q * kBlock + u] = row[k];
      }
  }
}

}  // namespace

void pack_recurrent(const float* w_hh, int H, float* packed) {
  const int blocks = H / kBlock;
  const std::size_t G = 4 * static_cast<std::size_t>(H);
  float* backward = packed + packed_size(H) / 2;
#pragma omp parallel for schedule(static)
  for (int p = 0; p < blocks; ++p) {
    pack_forward_block(w_hh, H, H, p, packed + static_cast<std::size_t>(p) * H * 64);
    // backward: [block][n][16]
    float* out = backward + p * G * kBlock;
    for (std::size_t n = 0; n < G; ++n)
      for (int u = 0; u < kBlock; ++u) out[n * kBlock + u] = w_hh[n * H + p * kBlock + u];
  }
}

std::size_t packed_forward_size(int K, int H) { return static_cast<std::size_t>(4) * K * H; }

void pack_forward(const float* w, int K, int H, float* packed) {
  const int blocks = H / kBlock;
#pragma omp parallel for schedule(static)
  for (int p = 0; p < blocks; ++p) pack_forward_block(w, K, H, p, packed + static_cast<std::size_t>(p) * K * 64);
}

namespace {

// One layer's time loop, run by thread `id` of a team of `team`.
void forward_team(const ForwardLayer& layer, int id, int team, StepBarrier& barrier) {
  LstmActivations<float>& acts = *layer.acts;
  const int H = layer.hidden, T = acts.steps, B = acts.batch, blocks = H / kBlock, input = layer.input;
  const std::size_t frame = static_cast<std::size_t>(B) * H, G = 4 * static_cast<std::size_t>(H);
  const Slice mine = slice_of(blocks, id, team);
  const RowTiles tiles(B, kForwardRows);
  for (int t = 0; t < T; ++t) {
    float* g = acts.gates.data() + t * B * G;
    const float* h_prev = acts.hidden.data() + t * frame;
    const float* c_prev = acts.cell.data() + t * frame;
    float* c = acts.cell.data() + (t + 1) * frame;
    float* h = acts.hidden.data() + (t + 1) * frame;
    float* tc = acts.tanh_c.data() + t * frame;
    const float* xt = layer.packed_w_ih ? layer.x + static_cast<std::size_t>(t) * B * input : nullptr;
    for (int p = mine.begin; p < mine.end; ++p) {
      const float* panel = layer.packed_w_hh + static_cast<std::size_t>(p) * H * 64;
      const float* input_panel = layer.packed_w_ih ? layer.packed_w_ih + static_cast<std::size_t>(p) * input * 64 : nullptr;
      for (int i = 0; i < tiles.count; ++i) {
        const int r = tiles.begin(i), rows = tiles.begin(i + 1) - r;
        const std::size_t at = static_cast<std::size_t>(r) * H;
        forward_tile_of(rows, std::make_integer_sequence<int, kForwardRows>{})(
            panel, input_panel, input, xt ? xt + static_cast<std::size_t>(r) * input : nullptr, H, h_prev + at,
            g + r * G, *layer.w, c_prev + at, c + at, tc + at, h + at, p * kBlock);
      }
    }
    barrier.wait();
  }
}

}  // namespace

namespace {

// Outputs [o0, o1) of a LinearProduct, four weight rows at a time (four
// streams in flight, the next four prefetched as they go), each dotted with
// every input row while it sits in L1.
template <int N>
CHOR_AVX512 void linear_block(const LinearProduct& P, int o) {
  const int K = P.hidden;
  const float* w = P.weight + static_cast<std::size_t>(o) * K;
  for (int r = 0; r < P.rows; ++r) {
    const float* x = P.x + static_cast<std::size_t>(r) * K;
    __m512 acc[N];
#pragma GCC unroll 4
    for (int j = 0; j < N; ++j) acc[j] = _mm512_setzero_ps();
    for (int k = 0; k < K; k += 16) {
      const __m512 xv = _mm512_loadu_ps(x + k);
#pragma GCC unroll 4
      for (int j = 0; j < N; ++j) {
        const float* wj = w + static_cast<std::size_t>(j) * K + k;
        if (r == 0) _mm_prefetch(reinterpret_cast<const char*>(wj + N * K), _MM_HINT_T0);
        acc[j] = _mm512_fmadd_ps(_mm512_loadu_ps(wj), xv, acc[j]);
      }
    }
#pragma GCC unroll 4
    for (int j = 0; j < N; ++j)
      P.out[static_cast<std::size_t>(r) * P.outputs + o + j] = P.bias[o + j] + _mm512_reduce_add_ps(acc[j]);
  }
}

void linear_rows(const LinearProduct& P, int o0, int o1) {
  int o = o0;
  for (; o + 4 <= o1; o += 4) linear_block<4>(P, o);
  for (; o < o1; ++o) linear_block<1>(P, o);
}

}  // namespace

void forward_layers(const ForwardLayer* layers, int count, const LinearProduct* then) {
  int threads = 1;
  for (int l = 0; l < count; ++l) {
    const ForwardLayer& layer = layers[l];
    const double k = layer.hidden + (layer.packed_w_ih ? layer.input : 0);
    threads = std::max(threads, threads_for(8.0 * layer.acts->batch * layer.hidden * k, layer.hidden / kBlock));
  }
  StepBarrier barrier;
#pragma omp parallel num_threads(threads)
  {
#pragma omp single
    barrier.set_threads(omp_get_num_threads());
    const int id = omp_get_thread_num(), team = omp_get_num_threads();
    for (int l = 0; l < count; ++l) forward_team(layers[l], id, team, barrier);
    if (then) {
      const Slice rows = slice_of(then->outputs, id, team);
      linear_rows(*then, rows.begin, rows.end);
    }
  }
}

void forward_steps(const LstmWeights<const float>& w, const float* packed, int H, LstmActivations<float>& acts) {
  const ForwardLayer layer{&w, packed, nullptr, 0, H, &acts, nullptr};
  forward_layers(&layer, 1);
}

// ---------------------------------------------------------------- backward

namespace {

// dh[r, 16 Z units from `block`'s] = sum_n dg[r, n] W_hh[n, those units],
// W_hh's columns packed per block as [n][16]: Z contiguous streams.
template <int R, int Z>
CHOR_AVX512 void backward_dh_tile(const float* blocks, int H, const float* dg, float* dh, int unit) {
  const int G = 4 * H;
  const std::size_t block_size = static_cast<std::size_t>(G) * kBlock;
  __m512 acc[R][Z];
  zero_tile(acc);
  for (int n = 0; n < G; ++n) {
    __m512 wz[Z];
#pragma GCC unroll 2
    for (int z = 0; z < Z; ++z) wz[z] = _mm512_loadu_ps(blocks + z * block_size + static_cast<std::size_t>(n) * kBlock);
#pragma GCC unroll 16
    for (int r = 0; r < R; ++r) {
      const __m512 d = _mm512_set1_ps(dg[static_cast<std::size_t>(r) * G + n]);
#pragma GCC unroll 2
      for (int z = 0; z < Z; ++z) acc[r][z] = _mm512_fmadd_ps(d, wz[z], acc[r][z]);
    }
  }
  store_tile(acc, H, dh, unit);
}

constexpr int kBackwardRows = 12;  // 12 x 2 accumulators + 2 weights + 1 broadcast

using BackwardTile = void (*)(const float*, int, const float*, float*, int);
template <int Z, int... R>
constexpr BackwardTile backward_tile_of(int rows, std::integer_sequence<int, R...>) {
  BackwardTile table[] = {backward_dh_tile<R + 1, Z>...};
  return table[rows - 1];
}

// dh for units [u0, u1) of every row from dg of the whole step, in strips of
// 32 units (16 for an odd last block).
void backward_dh(const float* packed_t, int B, int H, int u0, int u1, const float* dg, float* dh) {
  const std::size_t G = 4 * static_cast<std::size_t>(H);
  const RowTiles tiles(B, kBackwardRows);
  for (int u = u0; u < u1; u += 2 * kBlock) {
    const bool pair = u + 2 * kBlock <= u1;
    const float* blocks = packed_t + static_cast<std::size_t>(u / kBlock) * G * kBlock;
    for (int i = 0; i < tiles.count; ++i) {
      const int r = tiles.begin(i), rows = tiles.begin(i + 1) - r;
      const auto rows_seq = std::make_integer_sequence<int, kBackwardRows>{};
      const BackwardTile bt = pair ? backward_tile_of<2>(rows, rows_seq) : backward_tile_of<1>(rows, rows_seq);
      bt(blocks, H, dg + r * G, dh + static_cast<std::size_t>(r) * H, u);
    }
  }
}

}  // namespace

void backward_steps(const LstmWeights<const float>& w, const float* packed, int H, const LstmActivations<float>& acts,
                    const float* dy, float* dh, float* dc, float* dgates, LstmWeights<float>& grads) {
  const float* packed_t = packed + packed_size(H) / 2;
  const int B = acts.batch;
  const std::size_t G = 4 * static_cast<std::size_t>(H);
  backward_time_loop(
      acts.steps, H, threads_for(8.0 * B * H * H, (H / kBlock + 1) / 2),
      [&](int t, int u0, int u1) { cell_backward_at(t, u0, u1, w, acts, dy, dh, dc, dgates, grads); },
      [&](int t, int u0, int u1) { backward_dh(packed_t, B, H, u0, u1, dgates + t * B * G, dh); });
}

}  // namespace chor::nn::kernels
