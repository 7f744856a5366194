// chor-rnn: stacked peephole LSTM layers feeding an MDN head, its parameters
// in one flat buffer (so that optimizers, clipping and files see one array)
// with named views laid out as PyTorch's reference model names them.
#pragma once
#include <cstdint>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "nn/lstm.hpp"
#include "nn/head.hpp"

namespace chor::nn {

struct ModelConfig {
  int input = 75;      // c: values a frame
  int hidden = 1024;   // cells per LSTM layer
  int layers = 3;
  int mixtures = 20;   // m
  bool diagonal_sigma = false;
  double sigma_min = 1e-4;  // in normalized units
  // The MDN's means are offsets from the current frame (mu = x_t + z_mu), so it
  // models the motion x_{t+1} - x_t; the paper's model predicts x_{t+1} itself.
  bool delta = false;
  HeadKind head = HeadKind::Mdn;  // Mse: the plain regression LSTM, the paper's Figure 3 baseline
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

// Uniform(-1/sqrt(H), 1/sqrt(H)) for every parameter, as PyTorch's LSTM does.
template <typename T>
void init_parameters(const ModelLayout& layout, std::uint64_t seed, std::vector<T>& params);

// Everything one forward/backward over a [T+1, B, c] window needs, sized once.
template <typename T>
struct ModelWorkspace {
  std::vector<LstmActivations<T>> layers;
  std::vector<LstmBackwardScratch<T>> scratch;
  std::vector<T> z, dz, dtop, dlayer;  // head outputs and gradients
  std::vector<T> target;               // x_{t+1} - x_t when the model predicts motion
  std::vector<T> prediction;           // point predictions of x_{t+1}
  // With dropout: layer l's outputs times its mask, what layer l + 1 reads [layers - 1][T, B, H].
  std::vector<std::vector<T>> dropped;
  // W_hh of each layer packed for the AVX-512 time loop (float only). Packed
  // at every forward pass, unless the caller promises that the weights stay as
  // they are (generation): then once per params pointer, and W_ih too, for
  // single steps that read both in one pass.
  std::vector<std::vector<T>> packed_w_hh, packed_w_ih;
  bool weights_fixed = false;
  // Forward passes with bfloat16 products (float32 sums and weights), where
  // the CPU has AVX512_BF16: an inference option, validated against float32.
  bool bf16 = false;
  std::vector<std::vector<std::uint16_t>> bf16_w_hh, bf16_w_ih;
  const T* packed_for = nullptr;
  // Called during model_loss's backward pass each time grads[offset,
  // parameters) is final: the head's first, then each LSTM layer's from the
  // top. Data-parallel training starts summing those gradients over the ranks
  // while the rest are computed (train/gradient_reducer.hpp). Empty: not called.
  std::function<void(std::size_t offset)> gradients_ready;
};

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

// The loss of x[1..T] given x[0..T-1], x time-major [T+1, B, c]: the mean NLL
// per frame (MDN) or the mean squared error per value (regression). The head's
// outputs stay in ws.z [T*B, outputs].
// With grads (same layout as params, accumulated +=), also the backward pass.
// `state` (may be null) gives the initial state and receives the final one.
// `input` (may be null) [T, B, c] is what the network reads in place of
// x[0..T-1] (noisy frames in denoising training); the targets stay x[1..T],
// and a delta target is the motion from the frame read.
// `dropout` (may be null or empty: none) masks the outputs between layers in
// the forward and the backward pass (std::invalid_argument unless every mask
// is [T, B, H]).
template <typename T>
double model_loss(const ModelLayout& layout, const T* params, const T* x, int steps, int batch,
                  ModelWorkspace<T>& ws, T* grads, RecurrentState<T>* state = nullptr, const T* input = nullptr,
                  const LayerDropout<T>* dropout = nullptr);

// Forward only: the head's outputs for x [T, B, c] in ws.z [T*B, outputs],
// from and into `state` (null: from zeros, not kept). Generation runs it with T = 1.
// Never with dropout: it is the inference pass.
template <typename T>
void model_forward(const ModelLayout& layout, const T* params, const T* x, int steps, int batch,
                   ModelWorkspace<T>& ws, RecurrentState<T>* state);

// Draws one frame [c] from the head's output z for one stream: a component
// from softmax(alpha logits / temperature), then its Gaussian with sigma
// scaled by sigma_scale (1, 1: the paper's unbiased sampling). For the
// regression head, z itself.
struct SigmaKey {
  double seconds, factor;
  bool operator==(const SigmaKey&) const = default;
};
// The schedule's factor at `seconds` (1 for an empty schedule). A repeating
// schedule starts over every time its last key's time has passed.
double sigma_factor_at(const std::vector<SigmaKey>& schedule, double seconds, bool repeat = false);

struct SamplingControls {
  double temperature = 1.0;
  double sigma_scale = 1.0;
  bool most_likely = false;  // take the most likely component's mean
  // 0: every frame's draws are independent (the paper's). N > 0: the random
  // numbers behind the draws are correlated over about N frames
  // (SamplingNoise), so a stream keeps its component and its offsets from the
  // means change smoothly; each frame's draw still has the MDN's distribution.
  double noise_frames = 0;
  // Each component's density raised to 1/component_temperature and the
  // mixture renormalized, (pi_k N_k)^(1/tau): every width scales by sqrt(tau)
  // and component k's weight by pi_k^(1/tau - 1) times the product of its
  // sigmas^(1 - 1/tau), so below 1 the narrow, confident components gain and
  // every Gaussian tightens; above 1 the wide ones gain. 1: off.
  double component_temperature = 1.0;
  // A factor on sigma_scale that changes over the generation: keys (seconds
  // since the prime, factor), piecewise linear, held beyond the first and
  // last. Empty: constant. The generator applies it frame by frame
  // (sigma_factor_at); sample_frame reads sigma_scale only.
  std::vector<SigmaKey> sigma_schedule{};
  bool sigma_repeat = false;  // the schedule loops, its period its last key's time
};
template <typename T>
void sample_frame(const HeadShape& head, const T* z, const SamplingControls& controls, std::mt19937_64& rng, T* out);

// The random numbers one stream samples with when they are correlated over
// time: for the component and each dimension, a standard normal that is
// the output of two cascaded first-order filters of white noise (rho =
// exp(-1/N)), scaled to unit variance. Its spectrum falls as 1/f^4, so the
// frame-to-frame jitter of independent draws (whose third differences are
// what made generated dance jerk at 10x real dance's) is gone while every
// frame's draw keeps the MDN's distribution. Allocates only when constructed.
class SamplingNoise {
 public:
  SamplingNoise(int dims, double frames, std::mt19937_64& rng);
  void advance(std::mt19937_64& rng);  // the next frame's numbers
  double component_uniform() const;    // in (0, 1): picks the mixture component
  const double* normals() const { return out_.data() + 1; }  // [dims]
 private:
  double rho_, drive_, scale_;
  std::vector<double> first_, second_, out_;  // [1 + dims]: the component's, then each dimension's
};
// Draws as above, with the numbers of `noise` instead of fresh ones.
template <typename T>
void sample_frame(const HeadShape& head, const T* z, const SamplingControls& controls, const SamplingNoise& noise,
                  T* out);

// After model_loss: the point prediction of every x_{t+1} [T*B, c] (the
// mixture's mean for the MDN), in ws.prediction.
template <typename T>
const std::vector<T>& point_predictions(const ModelLayout& layout, const T* x, int steps, int batch,
                                        ModelWorkspace<T>& ws);

}  // namespace chor::nn
