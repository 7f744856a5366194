#include "nn/lstm.hpp"

#include <algorithm>
#include <cmath>
#include <type_traits>

#include "nn/blas.hpp"
#include "nn/gemm_bf16.hpp"
#include "nn/lstm_kernels.hpp"

namespace chor::nn {

namespace {

template <typename T>
T sigmoid(T v) {
  return T(1) / (T(1) + std::exp(-v));
}

}  // namespace

std::size_t LstmShape::parameters() const {
  const std::size_t h = hidden, in = input;
  return 4 * h * in + 4 * h * h + 4 * h + 3 * h;
}

template <typename T>
LstmWeights<T> LstmShape::weights(T* base) const {
  const std::size_t h = hidden, in = input;
  LstmWeights<T> w;
  w.w_ih = base;
  w.w_hh = w.w_ih + 4 * h * in;
  w.bias = w.w_hh + 4 * h * h;
  w.w_ci = w.bias + 4 * h;
  w.w_cf = w.w_ci + h;
  w.w_co = w.w_cf + h;
  return w;
}

template <typename T>
void LstmActivations<T>::resize(int t, int b, int h) {
  steps = t;
  batch = b;
  size = h;
  const std::size_t frame = static_cast<std::size_t>(b) * h;
  gates.resize(static_cast<std::size_t>(t) * frame * 4);
  cell.resize(static_cast<std::size_t>(t + 1) * frame);
  hidden.resize(static_cast<std::size_t>(t + 1) * frame);
  tanh_c.resize(static_cast<std::size_t>(t) * frame);
}

// ---------------------------------------------------------------- forward

namespace {

// Gate nonlinearities and the cell update for one step, fused in one pass.
// `g` holds the pre-activations on entry and the activations on exit.
template <typename T>
void lstm_cell_forward(int batch, int H, const LstmWeights<const T>& w, T* g, const T* c_prev, T* c, T* tc, T* h) {
  for (int b = 0; b < batch; ++b) {
    T* gi = g + static_cast<std::size_t>(b) * 4 * H;
    T* gf = gi + H;
    T* gg = gf + H;
    T* go = gg + H;
    const std::size_t row = static_cast<std::size_t>(b) * H;
    for (int k = 0; k < H; ++k) {
      const T cp = c_prev[row + k];
      const T i = sigmoid(gi[k] + w.w_ci[k] * cp);
      const T f = sigmoid(gf[k] + w.w_cf[k] * cp);
      const T gv = std::tanh(gg[k]);
      const T cv = f * cp + i * gv;
      const T o = sigmoid(go[k] + w.w_co[k] * cv);
      const T t = std::tanh(cv);
      gi[k] = i;
      gf[k] = f;
      gg[k] = gv;
      go[k] = o;
      c[row + k] = cv;
      tc[row + k] = t;
      h[row + k] = o * t;
    }
  }
}

}  // namespace

template <typename T>
void lstm_begin(int steps, int batch, int H, const T* h0, const T* c0, LstmActivations<T>& acts) {
  acts.resize(steps, batch, H);
  const std::size_t frame = static_cast<std::size_t>(batch) * H;
  if (h0) std::copy(h0, h0 + frame, acts.hidden.begin());
  else std::fill(acts.hidden.begin(), acts.hidden.begin() + frame, T(0));
  if (c0) std::copy(c0, c0 + frame, acts.cell.begin());
  else std::fill(acts.cell.begin(), acts.cell.begin() + frame, T(0));
}

void lstm_forward_bf16(const LstmShape& shape, const LstmWeights<const float>& w, const float* x, int steps, int batch,
                       const float* h0, const float* c0, LstmActivations<float>& acts, const std::uint16_t* packed_w_hh,
                       const std::uint16_t* packed_w_ih, std::vector<std::uint32_t>& pairs) {
  lstm_begin(steps, batch, shape.hidden, h0, c0, acts);
  kernels::forward_steps_bf16(w, packed_w_hh, packed_w_ih, shape.input, shape.hidden, acts, x, pairs);
}

template <typename T>
void lstm_forward(const LstmShape& shape, const LstmWeights<const T>& w, const T* x, int steps, int batch, const T* h0,
                  const T* c0, LstmActivations<T>& acts, const T* packed_w_hh) {
  const int H = shape.hidden, G = 4 * H;
  const std::size_t frame = static_cast<std::size_t>(batch) * H;
  lstm_begin(steps, batch, H, h0, c0, acts);
  // The input projections of all steps in one GEMM, bias included.
  T* gates = acts.gates.data();
  broadcast_rows(w.bias, steps * batch, G, gates);
  gemm(false, true, steps * batch, G, shape.input, T(1), x, shape.input, w.w_ih, shape.input, T(1), gates, G);
  if constexpr (std::is_same_v<T, float>) {
    if (packed_w_hh && kernels::applies(H)) return kernels::forward_steps(w, packed_w_hh, H, acts);
  }
  for (int t = 0; t < steps; ++t) {
    T* g = gates + static_cast<std::size_t>(t) * batch * G;
    const T* h_prev = acts.hidden.data() + t * frame;
    // Only the recurrent product runs per step.
    gemm(false, true, batch, G, H, T(1), h_prev, H, w.w_hh, H, T(1), g, G);
    lstm_cell_forward(batch, H, w, g, acts.cell.data() + t * frame, acts.cell.data() + (t + 1) * frame,
                      acts.tanh_c.data() + t * frame, acts.hidden.data() + (t + 1) * frame);
  }
}

// ---------------------------------------------------------------- backward

namespace {

// One step's gate gradients from dh (the output's) and dc (the cell's, from
// the step after). Writes the pre-activation gradients to dg, turns dc into
// the gradient of c_{t-1}, and accumulates the peephole gradients.
template <typename T>
void lstm_cell_backward(int batch, int H, const LstmWeights<const T>& w, const T* g, const T* c_prev, const T* c,
                        const T* tc, const T* dh, T* dc, T* dg, LstmWeights<T>& grads) {
  for (int b = 0; b < batch; ++b) {
    const std::size_t row = static_cast<std::size_t>(b) * H;
    const T* gi = g + row * 4;
    const T* gf = gi + H;
    const T* gg = gf + H;
    const T* go = gg + H;
    T* di = dg + row * 4;
    T* df = di + H;
    T* dgg = df + H;
    T* dout = dgg + H;
    for (int k = 0; k < H; ++k) {
      const T i = gi[k], f = gf[k], gv = gg[k], o = go[k], t = tc[row + k], cp = c_prev[row + k];
      const T dhv = dh[row + k];
      const T da_o = dhv * t * o * (T(1) - o);
      const T dcv = dc[row + k] + dhv * o * (T(1) - t * t) + da_o * w.w_co[k];
      const T da_i = dcv * gv * i * (T(1) - i);
      const T da_f = dcv * cp * f * (T(1) - f);
      const T da_g = dcv * i * (T(1) - gv * gv);
      di[k] = da_i;
      df[k] = da_f;
      dgg[k] = da_g;
      dout[k] = da_o;
      dc[row + k] = dcv * f + da_i * w.w_ci[k] + da_f * w.w_cf[k];
      grads.w_ci[k] += da_i * cp;
      grads.w_cf[k] += da_f * cp;
      grads.w_co[k] += da_o * c[row + k];
    }
  }
}

// The time loop on the BLAS: per step the cells' gradients, then one GEMM for
// dh_{t-1}. dh and dc hold the final state's gradients on entry, the initial
// state's on exit.
template <typename T>
void blas_backward_steps(const LstmWeights<const T>& w, int H, const LstmActivations<T>& acts, const T* dy, T* dh, T* dc,
                         T* dgates, LstmWeights<T>& grads) {
  const int G = 4 * H, steps = acts.steps, batch = acts.batch;
  const std::size_t frame = static_cast<std::size_t>(batch) * H;
  for (int t = steps - 1; t >= 0; --t) {
    const T* dyt = dy + t * frame;
    for (std::size_t k = 0; k < frame; ++k) dh[k] += dyt[k];
    T* dg = dgates + static_cast<std::size_t>(t) * batch * G;
    lstm_cell_backward(batch, H, w, acts.gates.data() + static_cast<std::size_t>(t) * batch * G,
                       acts.cell.data() + t * frame, acts.cell.data() + (t + 1) * frame,
                       acts.tanh_c.data() + t * frame, dh, dc, dg, grads);
    // dh_{t-1} = dgates_t W_hh
    gemm(false, false, batch, H, G, T(1), dg, G, w.w_hh, H, T(0), dh, H);
  }
}

// The bf16 loop for a mixed-precision pass, else the AVX-512 loop where it applies, else the BLAS one.
template <typename T>
void backward_steps(const LstmWeights<const T>& w, const T* packed, const std::uint16_t* bf16_w_hh, int H,
                    const LstmActivations<T>& acts, const T* dy, T* dh, T* dc, T* dgates, LstmWeights<T>& grads,
                    std::vector<std::uint32_t>& dg_pairs) {
  if constexpr (std::is_same_v<T, float>) {
    if (bf16_w_hh)
      return kernels::backward_steps_bf16(w, bf16_w_hh, H, acts, dy, dh, dc, dgates, grads, dg_pairs);
    if (packed && kernels::applies(H)) return kernels::backward_steps(w, packed, H, acts, dy, dh, dc, dgates, grads);
  }
  blas_backward_steps(w, H, acts, dy, dh, dc, dgates, grads);
}

}  // namespace

template <typename T>
void lstm_backward(const LstmShape& shape, const LstmWeights<const T>& w, const T* x, const LstmActivations<T>& acts,
                   const T* dy, const T* dh_last, const T* dc_last, LstmWeights<T>& grads, T* dx, T* dh0, T* dc0,
                   LstmBackwardScratch<T>& s, const T* packed_w_hh, const std::uint16_t* bf16_w_hh) {
  const bool bf16 = bf16_w_hh != nullptr;
  const int H = shape.hidden, G = 4 * H, steps = acts.steps, batch = acts.batch;
  const std::size_t frame = static_cast<std::size_t>(batch) * H;
  s.dgates.resize(static_cast<std::size_t>(steps) * batch * G);
  s.dh.resize(frame);
  s.dc.resize(frame);
  if (dc_last) std::copy(dc_last, dc_last + frame, s.dc.begin());
  else std::fill(s.dc.begin(), s.dc.end(), T(0));
  if (dh_last) std::copy(dh_last, dh_last + frame, s.dh.begin());
  else std::fill(s.dh.begin(), s.dh.end(), T(0));
  backward_steps(w, packed_w_hh, bf16_w_hh, H, acts, dy, s.dh.data(), s.dc.data(), s.dgates.data(), grads, s.dg_pairs);
  if (dh0) std::copy(s.dh.begin(), s.dh.end(), dh0);
  if (dc0) std::copy(s.dc.begin(), s.dc.end(), dc0);
  // Weight gradients over the whole window in large GEMMs.
  const int rows = steps * batch;
  const T* dgates = s.dgates.data();
  gemm_in(bf16, true, false, G, H, rows, T(1), dgates, G, acts.hidden.data(), H, T(1), grads.w_hh, H);  // h_{t-1}
  gemm_in(bf16, true, false, G, shape.input, rows, T(1), dgates, G, x, shape.input, T(1), grads.w_ih, shape.input);
  add_column_sums(dgates, rows, G, grads.bias);
  if (dx) gemm_in(bf16, false, false, rows, shape.input, G, T(1), dgates, G, w.w_ih, shape.input, T(0), dx, shape.input);
}

#define CHOR_INSTANTIATE_LSTM(T)                                                                                    \
  template LstmWeights<T> LstmShape::weights<T>(T*) const;                                                          \
  template LstmWeights<const T> LstmShape::weights<const T>(const T*) const;                                        \
  template struct LstmActivations<T>;                                                                               \
  template void lstm_begin<T>(int, int, int, const T*, const T*, LstmActivations<T>&);                              \
  template void lstm_forward<T>(const LstmShape&, const LstmWeights<const T>&, const T*, int, int, const T*, const T*,    \
                                LstmActivations<T>&, const T*);                                                     \
  template void lstm_backward<T>(const LstmShape&, const LstmWeights<const T>&, const T*, const LstmActivations<T>&,      \
                                 const T*, const T*, const T*, LstmWeights<T>&, T*, T*, T*,                         \
                                 LstmBackwardScratch<T>&, const T*, const std::uint16_t*);
CHOR_INSTANTIATE_LSTM(float)
CHOR_INSTANTIATE_LSTM(double)

}  // namespace chor::nn
