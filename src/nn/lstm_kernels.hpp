// The LSTM's time loops in float32 on AVX-512, threaded with OpenMP: per step
// one barrier, each thread owning a slice of the hidden units. The recurrent
// product and the gate arithmetic run fused in registers, reading W_hh straight
// from a layout packed once per weight update, so nothing is repacked per step
// (OpenBLAS repacks W_hh at every small GEMM). lstm.cpp falls back to the
// BLAS path (and double precision always takes it) when these do not apply.
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

#include "nn/lstm.hpp"

namespace chor::nn::kernels {

// The CPU runs AVX-512F and the kernels are enabled (tests switch them off to
// compare against the BLAS path).
bool available();
void set_enabled(bool on);
// Whether a layer of H units can run here.
bool applies(int hidden);

// W_hh [4H, H] rearranged twice, packed_size(H) floats: for the forward
// product, for each block of 16 units, for each k, the four gates' 16 weights
// [H/16][H][4][16]; then for the backward product, for each block of 16
// units, W_hh's 4H rows of those units [H/16][4H][16].
std::size_t packed_size(int hidden);
void pack_recurrent(const float* w_hh, int hidden, float* packed);

// A [4H, K] weight (W_ih, or W_hh with K = H) in the forward layout
// [H/16][K][4][16] alone: what inference reads (nn::PackedModel). Its W_ih
// lets generation's single steps take their input product from the kernel
// too (forward_layers: no GEMM call, one pass over the weights).
std::size_t packed_forward_size(int K, int hidden);
void pack_forward(const float* w, int K, int hidden, float* packed);

// The forward time loop of lstm_forward: on entry hidden[0] and cell[0] hold
// the initial state and acts.gates the input projections and bias of every
// step.
void forward_steps(const LstmWeights<const float>& w, const float* packed_w_hh, int hidden, LstmActivations<float>& acts);

// Several layers' forward loops in one OpenMP region, one after the other
// (layer l+1's x being layer l's outputs): a generation frame starts the
// threads once, not once a layer. Each as forward_steps, or, with
// packed_w_ih, adding bias and x_t W_ih in the kernel (x [T, B, input]).
struct ForwardLayer {
  const LstmWeights<const float>* w;
  const float* packed_w_hh;
  const float* packed_w_ih;  // null: acts.gates holds the input projections
  int input, hidden;
  LstmActivations<float>* acts;
  const float* x;
};
// A linear layer run in the same region after the last LSTM layer:
// out [rows, outputs] = bias + x [rows, hidden] W^T, W [outputs, hidden].
struct LinearProduct {
  const float* weight;
  const float* bias;
  int outputs, hidden, rows;
  const float* x;
  float* out;
};
void forward_layers(const ForwardLayer* layers, int count, const LinearProduct* then = nullptr);

// The backward time loop of lstm_backward: from dy [T, B, H] and the state
// gradients in dh and dc (on entry those of the final state, on exit those of
// the initial state), writes dgates [T, B, 4H] and accumulates the peephole
// gradients.
void backward_steps(const LstmWeights<const float>& w, const float* packed_w_hh, int hidden, const LstmActivations<float>& acts, const float* dy,
                    float* dh, float* dc, float* dgates, LstmWeights<float>& grads);

// bfloat16 products with float32 accumulation (AVX512_BF16), weights kept in
// float32 and rounded when packed: an inference option (generation and
// evaluation), measured against float32 in tests/nn/test_kernels.cpp.
bool bf16_available();
// A [4H, K] weight (W_ih or W_hh) as [H/16][K/2][4][16][2] bf16, K padded to even.
std::size_t packed_bf16_size(int K, int hidden);
void pack_bf16(const float* w, int K, int hidden, std::uint16_t* packed);
// The forward time loop with both products in the kernel, in bf16: on entry
// hidden[0] and cell[0] hold the initial state; x is [T, B, input]. `pairs`
// is scratch for each step's inputs in bf16 (lstm_kernels_bf16.cpp).
void forward_steps_bf16(const LstmWeights<const float>& w, const std::uint16_t* packed_w_hh,
                        const std::uint16_t* packed_w_ih, int input, int hidden, LstmActivations<float>& acts,
                        const float* x, std::vector<std::uint32_t>& pairs);

// Mixed-precision training's backward loop: W_hh's columns per block of 16
// units as bf16 pairs of its rows, [H/16][2H][16][2] (packed_recurrent_bf16_size
// values, half the float backward layout's bytes), and the backward time loop
// of backward_steps with each step's dh product in bf16 (the cells' gradients
// and dgates stay float32); `pairs` is scratch for each step's dg as bf16.
std::size_t packed_recurrent_bf16_size(int hidden);
void pack_recurrent_bf16(const float* w_hh, int hidden, std::uint16_t* packed);
void backward_steps_bf16(const LstmWeights<const float>& w, const std::uint16_t* packed_t, int hidden,
                         const LstmActivations<float>& acts, const float* dy, float* dh, float* dc, float* dgates,
                         LstmWeights<float>& grads, std::vector<std::uint32_t>& pairs);

}  // namespace chor::nn::kernels
