// One peephole LSTM layer (Graves 2013), forward and backward side by side.
//   i = sigmoid(W_i x + U_i h_{t-1} + b_i + w_ci * c_{t-1})
//   f = sigmoid(W_f x + U_f h_{t-1} + b_f + w_cf * c_{t-1})
//   g = tanh(W_g x + U_g h_{t-1} + b_g)
//   c_t = f * c_{t-1} + i * g
//   o = sigmoid(W_o x + U_o h_{t-1} + b_o + w_co * c_t)
//   h_t = o * tanh(c_t)
// Gate order i, f, g, o and weight layouts as PyTorch's, so that weights move
// between the two unchanged. Sequences are time-major: [T, B, features].
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

namespace chor::nn {

// Views of one layer's parameters (or of their gradients) in a flat buffer:
// LstmWeights<const T> reads the parameters, LstmWeights<T> writes gradients.
template <typename T>
struct LstmWeights {
  T* w_ih;  // [4H, in]
  T* w_hh;  // [4H, H]
  T* bias;  // [4H]
  T* w_ci;  // [H] peephole c_{t-1} -> i
  T* w_cf;  // [H] peephole c_{t-1} -> f
  T* w_co;  // [H] peephole c_t -> o
};

struct LstmShape {
  int input = 0;
  int hidden = 0;
  // Parameter count: the sizes of w_ih, w_hh, bias and three peepholes.
  std::size_t parameters() const;
  // Views into `base`, laid out in the order above (T const: a read-only view).
  template <typename T>
  LstmWeights<T> weights(T* base) const;
};

// What the forward pass keeps for the backward pass. Sized once per (T, B);
// the time loop allocates nothing.
template <typename T>
struct LstmActivations {
  int steps = 0, batch = 0, size = 0;  // size: the layer's hidden units H
  std::vector<T> gates;   // [T, B, 4H]: i, f, g, o after their nonlinearities
  std::vector<T> cell;    // [T+1, B, H]: c_{-1} (the initial state), c_0, ...
  std::vector<T> hidden;  // [T+1, B, H]: h_{-1}, h_0, ...
  std::vector<T> tanh_c;  // [T, B, H]
  void resize(int steps, int batch, int hidden_size);
  // The layer's outputs h_0 .. h_{T-1}, contiguous [T, B, H].
  const T* outputs() const { return hidden.data() + static_cast<std::size_t>(batch) * size; }
  // The final state h_{T-1}, c_{T-1} [B, H].
  const T* last_hidden() const { return hidden.data() + static_cast<std::size_t>(steps) * batch * size; }
  const T* last_cell() const { return cell.data() + static_cast<std::size_t>(steps) * batch * size; }
};

// Scratch for the backward pass, reused across calls.
template <typename T>
struct LstmBackwardScratch {
  std::vector<T> dgates;  // [T, B, 4H] pre-activation gradients
  std::vector<T> dh;      // [B, H]
  std::vector<T> dc;      // [B, H]
  std::vector<std::uint32_t> dg_pairs;  // bf16: each step's dgates as bfloat16 pairs
};

// Sizes the activations for T steps and puts the initial state (zeros where
// null) first: what lstm_forward does before its time loop.
template <typename T>
void lstm_begin(int steps, int batch, int hidden, const T* h0, const T* c0, LstmActivations<T>& acts);

// Forward over x [T, B, in] from the state (h0, c0) [B, H] (null: zeros).
// packed_w_hh: W_hh as kernels::pack_recurrent lays it out, for the AVX-512
// time loops (float only; null: the BLAS path). The same for the backward.
template <typename T>
void lstm_forward(const LstmShape& shape, const LstmWeights<const T>& w, const T* x, int steps, int batch, const T* h0,
                  const T* c0, LstmActivations<T>& acts, const T* packed_w_hh = nullptr);

// The forward pass with both products in bfloat16 (float32 sums), from
// weights packed by kernels::pack_bf16; needs kernels::bf16_available().
// `pairs` is the pass's scratch for its inputs in bfloat16.
void lstm_forward_bf16(const LstmShape& shape, const LstmWeights<const float>& w, const float* x, int steps, int batch,
                       const float* h0, const float* c0, LstmActivations<float>& acts, const std::uint16_t* packed_w_hh,
                       const std::uint16_t* packed_w_ih, std::vector<std::uint32_t>& pairs);

// Backward: dy [T, B, H] is the loss gradient of every output h_t, dh_last and
// dc_last [B, H] (may be null) that of the final state. Accumulates into grads
// (+=); writes dx [T, B, in] if not null, and dh0, dc0 [B, H] if not null.
// bf16_w_hh (float only, W_hh packed by kernels::pack_recurrent_bf16; needs
// nn::bf16_training_available): mixed-precision training, every product of
// the pass in bfloat16 with float32 sums: the time loop's, the weight
// gradients' and dx's.
template <typename T>
void lstm_backward(const LstmShape& shape, const LstmWeights<const T>& w, const T* x, const LstmActivations<T>& acts,
                   const T* dy, const T* dh_last, const T* dc_last, LstmWeights<T>& grads, T* dx, T* dh0, T* dc0,
                   LstmBackwardScratch<T>& scratch, const T* packed_w_hh = nullptr,
                   const std::uint16_t* bf16_w_hh = nullptr);

}  // namespace chor::nn
