// The AVX-512 pieces the float32 and the bfloat16 time loops share
// (lstm_kernels.cpp, lstm_kernels_bf16.cpp): vector exp/sigmoid/tanh, the
// threads' slices and step barrier, the cell update from gates in registers
// and its backward.
// Private to src/nn: include it only from those two files.
#pragma once
#include <immintrin.h>
#include <omp.h>

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <thread>

#include "nn/lstm.hpp"

// Only these functions use AVX-512, by attribute: the rest of the library, and
// any inline code this file shares with it, stays baseline x86-64.
#define CHOR_AVX512 __attribute__((target("avx512f,avx512dq,fma")))

// GCC 12's AVX-512 intrinsics start from _mm512_undefined_ps(), which its own
// -W(maybe-)uninitialized then flags at inlined min/max/scalef/reduce (GCC bug 105593).
#pragma GCC diagnostic ignored "-Wuninitialized"
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

namespace chor::nn::kernels {
namespace {

constexpr int kBlock = 16;  // units per zmm register
constexpr int kForwardRows = 6;  // 6 x 4 accumulators + 4 weights + 1 broadcast of 32 registers
// With one or two rows a step streams the weights from L3 faster than the
// hardware prefetcher fetches them: asking 6 KB ahead measured +15-30 %
// single-stream frames/s (S and P).
constexpr int kPrefetchAhead = 1536;  // floats

// ---------------------------------------------------------------- math
// exp by Cody-Waite range reduction and Cephes' degree-6 polynomial (about
// 1 ulp on the clamped range), then scalef by the power of two.
CHOR_AVX512 inline __m512 exp16(__m512 x) {
  x = _mm512_min_ps(_mm512_max_ps(x, _mm512_set1_ps(-88.0f)), _mm512_set1_ps(88.0f));
  const __m512 n = _mm512_roundscale_ps(_mm512_mul_ps(x, _mm512_set1_ps(1.44269504088896341f)),
                                        _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
  __m512 r = _mm512_fnmadd_ps(n, _mm512_set1_ps(0.693359375f), x);
  r = _mm512_fnmadd_ps(n, _mm512_set1_ps(-2.12194440e-4f), r);
  __m512 p = _mm512_set1_ps(1.9875691500e-4f);
  p = _mm512_fmadd_ps(p, r, _mm512_set1_ps(1.3981999507e-3f));
  p = _mm512_fmadd_ps(p, r, _mm512_set1_ps(8.3334519073e-3f));
  p = _mm512_fmadd_ps(p, r, _mm512_set1_ps(4.1665795894e-2f));
  p = _mm512_fmadd_ps(p, r, _mm512_set1_ps(1.6666665459e-1f));
  p = _mm512_fmadd_ps(p, r, _mm512_set1_ps(5.0000001201e-1f));
  p = _mm512_fmadd_ps(p, _mm512_mul_ps(r, r), _mm512_add_ps(r, _mm512_set1_ps(1.0f)));
  return _mm512_scalef_ps(p, n);
}

CHOR_AVX512 inline __m512 sigmoid16(__m512 x) {
  const __m512 one = _mm512_set1_ps(1.0f);
  return _mm512_div_ps(one, _mm512_add_ps(one, exp16(_mm512_sub_ps(_mm512_setzero_ps(), x))));
}

// tanh: near 0 Cephes' odd polynomial (relative error ~1 ulp), elsewhere
// 1 - 2 / (1 + e^{2x}), exact at both saturations.
CHOR_AVX512 inline __m512 tanh16(__m512 x) {
  const __m512 one = _mm512_set1_ps(1.0f);
  const __m512 e = exp16(_mm512_add_ps(x, x));
  const __m512 far = _mm512_sub_ps(one, _mm512_div_ps(_mm512_set1_ps(2.0f), _mm512_add_ps(one, e)));
  const __m512 z = _mm512_mul_ps(x, x);
  __m512 p = _mm512_set1_ps(-5.70498872745e-3f);
  p = _mm512_fmadd_ps(p, z, _mm512_set1_ps(2.06390887954e-2f));
  p = _mm512_fmadd_ps(p, z, _mm512_set1_ps(-5.37397155531e-2f));
  p = _mm512_fmadd_ps(p, z, _mm512_set1_ps(1.33314422036e-1f));
  p = _mm512_fmadd_ps(p, z, _mm512_set1_ps(-3.33332819422e-1f));
  const __m512 near = _mm512_fmadd_ps(_mm512_mul_ps(p, z), x, x);
  const __mmask16 small = _mm512_cmp_ps_mask(z, _mm512_set1_ps(0.625f * 0.625f), _CMP_LT_OQ);
  return _mm512_mask_blend_ps(small, far, near);
}

// The slice [begin, end) of `count` items that thread `id` of `threads` owns.
struct Slice {
  int begin, end;
};
Slice slice_of(int count, int id, int threads) {
  return {static_cast<int>(static_cast<long>(count) * id / threads),
          static_cast<int>(static_cast<long>(count) * (id + 1) / threads)};
}

// The barrier between time steps: spinning on a cache line, then yielding.
// libgomp's barrier sleeps on a futex once its spin budget runs out (soon, on
// a loaded machine), and every wake-up is an interrupt to the other core,
// hundreds a training step.
class StepBarrier {
 public:
  // Called by one thread of the team, before a barrier between the others.
  void set_threads(int threads) { threads_ = threads; }
  void wait() {
    if (threads_ == 1) return;
    const int phase = phase_.load(std::memory_order_relaxed);
    if (arrived_.fetch_add(1, std::memory_order_acq_rel) + 1 == threads_) {
      arrived_.store(0, std::memory_order_relaxed);
      phase_.store(phase + 1, std::memory_order_release);
      return;
    }
    for (int spins = 0; phase_.load(std::memory_order_acquire) == phase; ++spins) {
      if (spins < (1 << 14)) _mm_pause();
      else std::this_thread::yield();
    }
  }

 private:
  alignas(64) std::atomic<int> arrived_{0};
  alignas(64) std::atomic<int> phase_{0};
  int threads_ = 1;
};

// The batch in tiles of at most `most` rows whose sizes differ by at most one
// (32 rows: 6 6 5 5 5 5, not 6 6 6 6 6 2: a tile streams the weights once
// whatever its row count). Tile i is [begin(i), begin(i + 1)).
struct RowTiles {
  int rows, count;
  RowTiles(int rows_, int most) : rows(rows_), count((rows_ + most - 1) / most) {}
  int begin(int i) const { return static_cast<int>(static_cast<long>(rows) * i / count); }
};

// Threads for a loop whose every step does `flops`: below 1e5 FLOP (0.1
// MFLOP) a step the barrier costs more than the second core gives.
int threads_for(double flops, int slices) {
  const int most = omp_get_max_threads();
  const int by_work = flops < 1e5 ? 1 : most;
  return std::max(1, std::min({most, by_work, slices}));
}

// The cell update of R rows x 16 units from the gates' pre-activations in
// registers; writes the activations to g and the new state.
template <int R>
CHOR_AVX512 inline void cell_update(const __m512 (&acc)[R][4], int H, float* g, const LstmWeights<const float>& w,
                                    const float* c_prev, float* c, float* tc, float* h, int unit) {
  const std::size_t G = 4 * static_cast<std::size_t>(H);
  const __m512 wci = _mm512_loadu_ps(w.w_ci + unit), wcf = _mm512_loadu_ps(w.w_cf + unit),
               wco = _mm512_loadu_ps(w.w_co + unit);
#pragma GCC unroll 16
  for (int r = 0; r < R; ++r) {
    const std::size_t row = static_cast<std::size_t>(r) * H + unit;
    const __m512 cp = _mm512_loadu_ps(c_prev + row);
    const __m512 i = sigmoid16(_mm512_fmadd_ps(wci, cp, acc[r][0]));
    const __m512 f = sigmoid16(_mm512_fmadd_ps(wcf, cp, acc[r][1]));
    const __m512 gv = tanh16(acc[r][2]);
    const __m512 cv = _mm512_fmadd_ps(f, cp, _mm512_mul_ps(i, gv));
    const __m512 o = sigmoid16(_mm512_fmadd_ps(wco, cv, acc[r][3]));
    const __m512 t = tanh16(cv);
    float* gr = g + r * G + unit;
    _mm512_storeu_ps(gr, i);
    _mm512_storeu_ps(gr + H, f);
    _mm512_storeu_ps(gr + 2 * H, gv);
    _mm512_storeu_ps(gr + 3 * H, o);
    _mm512_storeu_ps(c + row, cv);
    _mm512_storeu_ps(tc + row, t);
    _mm512_storeu_ps(h + row, _mm512_mul_ps(o, t));
  }
}

// One step's cell backward for units [u0, u1) of every row (see lstm.cpp's
// lstm_cell_backward for the scalar form of the same equations).
CHOR_AVX512 void cell_backward(int B, int H, int u0, int u1, const LstmWeights<const float>& w, const float* g,
                               const float* c_prev, const float* c, const float* tc, const float* dy, float* dh,
                               float* dc, float* dg, LstmWeights<float>& grads) {
  const std::size_t G = 4 * static_cast<std::size_t>(H);
  const __m512 one = _mm512_set1_ps(1.0f);
  for (int u = u0; u < u1; u += kBlock) {
    const __m512 wci = _mm512_loadu_ps(w.w_ci + u), wcf = _mm512_loadu_ps(w.w_cf + u),
                 wco = _mm512_loadu_ps(w.w_co + u);
    __m512 gci = _mm512_setzero_ps(), gcf = _mm512_setzero_ps(), gco = _mm512_setzero_ps();
    for (int b = 0; b < B; ++b) {
      const std::size_t row = static_cast<std::size_t>(b) * H + u;
      const float* gr = g + b * G + u;
      const __m512 i = _mm512_loadu_ps(gr), f = _mm512_loadu_ps(gr + H), gv = _mm512_loadu_ps(gr + 2 * H),
                   o = _mm512_loadu_ps(gr + 3 * H);
      const __m512 t = _mm512_loadu_ps(tc + row), cp = _mm512_loadu_ps(c_prev + row);
      const __m512 dhv = _mm512_add_ps(_mm512_loadu_ps(dh + row), _mm512_loadu_ps(dy + row));
      const __m512 da_o = _mm512_mul_ps(_mm512_mul_ps(dhv, t), _mm512_mul_ps(o, _mm512_sub_ps(one, o)));
      __m512 dcv = _mm512_add_ps(_mm512_loadu_ps(dc + row),
                                 _mm512_mul_ps(_mm512_mul_ps(dhv, o), _mm512_fnmadd_ps(t, t, one)));
      dcv = _mm512_fmadd_ps(da_o, wco, dcv);
      const __m512 da_i = _mm512_mul_ps(_mm512_mul_ps(dcv, gv), _mm512_mul_ps(i, _mm512_sub_ps(one, i)));
      const __m512 da_f = _mm512_mul_ps(_mm512_mul_ps(dcv, cp), _mm512_mul_ps(f, _mm512_sub_ps(one, f)));
      const __m512 da_g = _mm512_mul_ps(_mm512_mul_ps(dcv, i), _mm512_fnmadd_ps(gv, gv, one));
      float* dr = dg + b * G + u;
      _mm512_storeu_ps(dr, da_i);
      _mm512_storeu_ps(dr + H, da_f);
      _mm512_storeu_ps(dr + 2 * H, da_g);
      _mm512_storeu_ps(dr + 3 * H, da_o);
      __m512 dcp = _mm512_mul_ps(dcv, f);
      dcp = _mm512_fmadd_ps(da_i, wci, dcp);
      dcp = _mm512_fmadd_ps(da_f, wcf, dcp);
      _mm512_storeu_ps(dc + row, dcp);
      gci = _mm512_fmadd_ps(da_i, cp, gci);
      gcf = _mm512_fmadd_ps(da_f, cp, gcf);
      gco = _mm512_fmadd_ps(da_o, _mm512_loadu_ps(c + row), gco);
    }
    _mm512_storeu_ps(grads.w_ci + u, _mm512_add_ps(_mm512_loadu_ps(grads.w_ci + u), gci));
    _mm512_storeu_ps(grads.w_cf + u, _mm512_add_ps(_mm512_loadu_ps(grads.w_cf + u), gcf));
    _mm512_storeu_ps(grads.w_co + u, _mm512_add_ps(_mm512_loadu_ps(grads.w_co + u), gco));
  }
}

// A dh tile's accumulators, R rows x 16 Z units: zeroed, and stored into dh [rows, H] from `unit`.
template <int R, int Z>
CHOR_AVX512 inline void zero_tile(__m512 (&acc)[R][Z]) {
#pragma GCC unroll 16
  for (int r = 0; r < R; ++r)
#pragma GCC unroll 2
    for (int z = 0; z < Z; ++z) acc[r][z] = _mm512_setzero_ps();
}
template <int R, int Z>
CHOR_AVX512 inline void store_tile(const __m512 (&acc)[R][Z], int H, float* dh, int unit) {
#pragma GCC unroll 16
  for (int r = 0; r < R; ++r)
#pragma GCC unroll 2
    for (int z = 0; z < Z; ++z) _mm512_storeu_ps(dh + static_cast<std::size_t>(r) * H + unit + 16 * z, acc[r][z]);
}

// Step t's cell backward for units [u0, u1) of every row, from the pass's activations.
inline void cell_backward_at(int t, int u0, int u1, const LstmWeights<const float>& w, const LstmActivations<float>& acts,
                             const float* dy, float* dh, float* dc, float* dgates, LstmWeights<float>& grads) {
  const int B = acts.batch, H = acts.size;
  const std::size_t frame = static_cast<std::size_t>(B) * H, G = 4 * static_cast<std::size_t>(H);
  cell_backward(B, H, u0, u1, w, acts.gates.data() + t * B * G, acts.cell.data() + t * frame,
                acts.cell.data() + (t + 1) * frame, acts.tanh_c.data() + t * frame, dy + t * frame, dh, dc,
                dgates + t * B * G, grads);
}

// The backward time loop of both precisions: each thread owns whole 32-unit
// strips [u0, u1), so that its dh tiles and its cells coincide; per step,
// dh_{t-1} = dg_t W_hh for its units (dh_product(t, u0, u1)), then step t-1's
// cells of the same units (cell(t - 1, u0, u1)), then one barrier.
template <typename Cell, typename Product>
void backward_time_loop(int T, int H, int threads, const Cell& cell, const Product& dh_product) {
  const int strips_of_32 = (H / kBlock + 1) / 2;
  StepBarrier barrier;
#pragma omp parallel num_threads(threads)
  {
#pragma omp single
    barrier.set_threads(omp_get_num_threads());
    const Slice strips = slice_of(strips_of_32, omp_get_thread_num(), omp_get_num_threads());
    const int u0 = strips.begin * 2 * kBlock, u1 = std::min(H, strips.end * 2 * kBlock);
    cell(T - 1, u0, u1);
    barrier.wait();
    for (int t = T - 1; t >= 0; --t) {
      dh_product(t, u0, u1);
      if (t > 0) cell(t - 1, u0, u1);
      barrier.wait();
    }
  }
}

}  // namespace
}  // namespace chor::nn::kernels
