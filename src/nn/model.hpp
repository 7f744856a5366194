// chor-rnn: stacked peephole LSTM layers feeding an MDN head, its parameters
// in one flat buffer (so that optimizers, clipping and files see one array)
// with named views laid out as PyTorch's reference model names them.
#pragma once
#include <cstdint>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "nn/head.hpp"
#include "nn/lstm.hpp"
#include "nn/lstm_kernels.hpp"
#include "nn/sampling.hpp"

namespace chor::nn {

struct ModelConfig {
  int input = 75;      // c: values a frame the network predicts (the first c of each frame it reads)
  int hidden = 1024;   // cells per LSTM layer
  int layers = 3;
  int mixtures = 20;   // m
  bool diagonal_sigma = false;
  double sigma_min = 1e-4;  // in normalized units
  // The MDN's means are offsets from the current frame (mu = x_t + z_mu), so it
  // models the motion x_{t+1} - x_t; the paper's model predicts x_{t+1} itself.
  bool delta = false;
  HeadKind head = HeadKind::Mdn;  // Mse: the plain regression LSTM, the paper's Figure 3 baseline
  // Values a frame the network reads beside the frame it predicts, observed
  // and never predicted (issue 16's partner model: the leader's frame beside
  // the follower's own). A frame read is [own (input values) | condition
  // (condition values)]; layer 0 reads all of it, the head predicts the
  // first `input`. 0: the plain model. Last, so that positional initializers
  // of the fields above keep their meaning.
  int condition = 0;

  // Values a frame the network reads: layer 0's input width.
  int read_width() const { return input + condition; }
  void validate() const;    // throws ParameterError naming the field
};

// One named tensor in the flat parameter buffer.
struct TensorInfo {
  std::string name;  // e.g. "rnn.layers.0.weight_ih", "head.lin.weight"
  std::vector<std::size_t> shape;
  std::size_t offset = 0, size = 0;
};

struct ModelLayout {
  ModelConfig config;
  std::vector<LstmShape> lstm;
  HeadShape head;
  std::vector<TensorInfo> tensors;
  std::size_t parameters = 0;
  std::size_t lstm_offset(int layer) const;
  std::size_t head_offset() const;
  const TensorInfo* find(const std::string& name) const;
};

ModelLayout make_layout(const ModelConfig& config);

// Appends a tensor at `offset` and moves `offset` past it.
void append_tensor(std::vector<TensorInfo>& tensors, std::size_t& offset, std::string name,
                   std::vector<std::size_t> shape);
// An LSTM layer's six tensors, PREFIX + "weight_ih" ... "w_co", in the order LstmShape::weights lays them out.
void append_lstm_tensors(std::vector<TensorInfo>& tensors, std::size_t& offset, const std::string& prefix,
                         const LstmShape& shape);

// Uniform(-1/sqrt(H), 1/sqrt(H)) for every parameter, as PyTorch's LSTM does.
template <typename T>
void init_parameters(const ModelLayout& layout, std::uint64_t seed, std::vector<T>& params);

// The activations of one forward/backward pass over a [T+1, B, w] window and
// the pass's scratch, sized once and reused; it caches nothing between
// passes (inference's packed weights are a PackedModel, packed_model.hpp).
template <typename T>
struct ModelWorkspace {
  std::vector<LstmActivations<T>> layers;
  std::vector<LstmBackwardScratch<T>> scratch;
  std::vector<T> z, dz, dtop, dlayer;  // head outputs and gradients
  // The targets [T*B, c] where x[1..T] is not them as it stands: x_{t+1} - x_t
  // when the model predicts motion, the first c values of x_{t+1} with a condition.
  std::vector<T> target;
  std::vector<T> prediction;           // point predictions of x_{t+1} [T*B, c]
  // With dropout: layer l's outputs times its mask, what layer l + 1 reads [layers - 1][T, B, H].
  std::vector<std::vector<T>> dropped;
  // A training pass's W_hh of each layer in the AVX-512 loops' layout
  // (float only), packed by the pass for its forward and backward time loops:
  // the weights change between passes.
  std::vector<std::vector<T>> recurrent_panels;
  // Mixed-precision training (float only; set by the trainer where
  // bf16_training_available): every big product of model_loss's passes in
  // bfloat16 with float32 sums, W_ih and W_hh packed as bf16 by each pass.
  // Parameters, gradients, the cell state and the loss stay float32.
  bool bf16 = false;
  std::vector<std::vector<std::uint16_t>> bf16_recurrent, bf16_input;  // the forward loop's (kernels::pack_bf16)
  std::vector<std::vector<std::uint16_t>> bf16_recurrent_t;            // the backward loop's (pack_recurrent_bf16)
  // An inference pass's scratch: a single step's layers in one region, each
  // step's inputs as bfloat16 pairs.
  std::vector<kernels::ForwardLayer> step_plan;
  std::vector<std::uint32_t> bf16_pairs;
};

// Whether training passes can run in bfloat16 here: an AVX512_BF16 CPU, chor's kernels on, H a multiple of 16;
// and if not, why (a message for --bf16's refusal; empty where it can).
bool bf16_training_available(const ModelConfig& config);
std::string bf16_training_refusal(const ModelConfig& config);

// The state carried between windows (truncated BPTT) or generation steps: [layers][B, H] each.
template <typename T>
struct RecurrentState {
  std::vector<std::vector<T>> h, c;
};

// Dropout between the LSTM layers, as PyTorch's nn.LSTM(dropout=p) (training
// only): layer l's outputs h [T, B, H] are multiplied by masks[l] before layer
// l + 1 reads them, for every layer but the top one; a mask holds 0 or
// 1/(1-p) (inverted dropout: inference needs no rescaling), one value per
// element and time step. The backward pass multiplies the gradient flowing
// down by the same mask. The state carried out (h_n) is the layer's own,
// undropped, as PyTorch's.
template <typename T>
struct LayerDropout {
  std::vector<std::vector<T>> masks;  // [layers - 1][T, B, H]; empty: no dropout
};

// Called during model_loss's backward pass each time grads[offset,
// parameters) is final: the head's first, then each LSTM layer's from the
// top. Data-parallel training starts summing those gradients over the ranks
// while the rest are computed (train/gradient_reducer.hpp). Empty: not called.
using GradientsReady = std::function<void(std::size_t offset)>;

// The loss of x[1..T] given x[0..T-1], x time-major [T+1, B, w] with w =
// config.read_width() (c = config.input; w = c without a condition): the mean
// NLL per frame (MDN) or the mean squared error per value (regression) of the
// first c values of each frame, the targets; a frame's condition values are
// read, never predicted (those of x[T] are not read at all). The head's
// outputs stay in ws.z [T*B, outputs].
// With grads (same layout as params, accumulated +=), also the backward pass.
// `state` (may be null) gives the initial state and receives the final one.
// `input` (may be null) [T, B, w] is what the network reads in place of
// x[0..T-1] (noisy frames in denoising training); the targets stay x[1..T]'s,
// and a delta target is the motion from the frame read.
// `dropout` (may be null or empty: none) masks the outputs between layers in
// the forward and the backward pass (std::invalid_argument unless every mask
// is [T, B, H]).
// `dread` (may be null) [T, B, w] gets the gradient of the loss with respect to
// what layer 0 read, through the network (a delta target's own dependence on
// the frame read is not in it): how a VAE's decoder passes its gradient to the
// latent code in each frame's condition values (nn/vae.hpp).
// This is training's pass: it packs W_hh for the AVX-512 loops every time.
template <typename T>
double model_loss(const ModelLayout& layout, const T* params, const T* x, int steps, int batch,
                  ModelWorkspace<T>& ws, T* grads, RecurrentState<T>* state = nullptr, const T* input = nullptr,
                  const LayerDropout<T>* dropout = nullptr, const GradientsReady& gradients_ready = {},
                  T* dread = nullptr);

// Forward only: the head's outputs for x [T, B, w] in ws.z [T*B, outputs],
// from and into `state` (null: from zeros, not kept). Never with dropout: it
// is the inference pass, on weights that may change between calls (training's
// auto-conditioning; double precision in tests). Inference on fixed weights
// packs them once and takes model_forward(const PackedModel&, ...).
template <typename T>
void model_forward(const ModelLayout& layout, const T* params, const T* x, int steps, int batch,
                   ModelWorkspace<T>& ws, RecurrentState<T>* state);

// After model_loss: the point prediction of every x_{t+1} [T*B, c] (the
// mixture's mean for the MDN), in ws.prediction; x [T(+1), B, w] are the
// frames read (a delta target's predictions are offsets from their first c
// values).
template <typename T>
const std::vector<T>& point_predictions(const ModelLayout& layout, const T* x, int steps, int batch,
                                        ModelWorkspace<T>& ws);

}  // namespace chor::nn
