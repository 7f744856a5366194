// The recurrent VAE of issue 32, a movement vocabulary: an LSTM encoder reads
// a phrase of P frames (forwards, and backwards too when bidirectional) and
// gives a diagonal Gaussian posterior q(z | phrase) = N(mu, diag(exp(logvar)));
// chor-rnn's own LSTM + MDN, reading z beside every frame of the phrase
// (ModelConfig::condition), decodes it. A window holds K phrases and is decoded
// in one pass, so each phrase's decoder starts from the state the one before
// left (successive phrases chain).
//   loss = NLL per frame + beta * sum_j max(KL_j, free_bits) / P
// KL_j = the mean over the batch's phrases of dimension j's
// KL(q || N(0, 1)) = (mu^2 + exp(logvar) - 1 - logvar) / 2: per phrase, so
// over P to weigh it per frame beside the NLL. A dimension under its free
// bits (Kingma et al. 2016) is not pushed further down, against posterior
// collapse, the known failure of LSTM VAEs.
//
// A window x [K*P + 1, B, c], time-major: frame 0 is the context the decoder
// reads first (the frame before the first phrase); phrase k is frames
// k*P + 1 .. k*P + P, the targets of the decoder's rows k*P .. k*P + P - 1,
// which read z_k. The decoder's parameters come first in the flat buffer, so
// a VAE's decoder is a chor-rnn model (ModelLayout) at offset 0.
#pragma once
#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "nn/head.hpp"
#include "nn/lstm.hpp"
#include "nn/model.hpp"

namespace chor::nn {

struct VaeConfig {
  ModelConfig decoder;  // decoder.condition: the latent code's size
  int encoder_hidden = 256;
  int phrase = 30;      // P: frames a phrase
  bool bidirectional = true;
  int latent() const { return decoder.condition; }
  int directions() const { return bidirectional ? 2 : 1; }
  void validate() const;  // throws ParameterError naming the field
};

struct VaeLayout {
  VaeConfig config;
  ModelLayout decoder;    // parameters [0, decoder.parameters)
  LstmShape encoder;      // each direction's: c in, encoder_hidden out
  HeadShape posterior;    // linear [2 latent, directions * encoder_hidden]: mu | logvar
  std::vector<TensorInfo> tensors;  // the decoder's, then "encoder.fwd.*", "encoder.bwd.*", "posterior.lin.*"
  std::size_t parameters = 0;
  // The decoder's shape holding every tensor of the VAE: what run folders
  // store and load (the decoder's tensors first, so its offsets hold).
  ModelLayout whole;
  std::size_t encoder_offset(int direction) const;
  std::size_t posterior_offset() const;
};

VaeLayout make_vae_layout(const VaeConfig& config);

// The decoder as init_parameters does it; the encoder and posterior
// Uniform(-1/sqrt(fan), 1/sqrt(fan)) for their own widths.
template <typename T>
void init_vae_parameters(const VaeLayout& layout, std::uint64_t seed, std::vector<T>& params);

template <typename T>
struct VaeWorkspace {
  ModelWorkspace<T> decoder;
  LstmActivations<T> forwards, backwards;  // the encoder's two directions
  LstmBackwardScratch<T> scratch;
  std::vector<T> phrases, reversed;  // [P, K*B, c]: each phrase in time order and reversed
  std::vector<T> summary;            // [K*B, directions * He]: each direction's last h
  std::vector<T> stats;              // [K*B, 2Z]: mu | logvar, phrase k of window b at row k*B + b
  std::vector<T> z;                  // [K*B, Z]: what the decoder read
  std::vector<T> read, dread;        // the decoder's window [K*P + 1, B, c + Z] and its gradient [K*P, B, c + Z]
  std::vector<T> dstats, dsummary, dlast, zeros;
  std::vector<T> panels[2];  // each direction's W_hh for the AVX-512 time loops (float only), packed each encode
};

struct VaeLoss {
  double nll = 0;   // per frame
  double kl = 0;    // nats a phrase: sum_j KL_j (without free bits)
  double loss = 0;  // what is minimized: nll + beta * sum_j max(KL_j, free_bits) / P
};

struct VaeTerms {
  double beta = 1;
  double free_bits = 0;  // nats per latent dimension
};

// Each phrase's posterior: ws.stats [K*B, 2Z] for x [K*P + 1, B, c].
template <typename T>
void vae_encode(const VaeLayout& layout, const T* params, const T* x, int phrases, int batch, VaeWorkspace<T>& ws);

// The posterior means [count, Z] of `count` phrases, each P contiguous frames
// [P, c] starting at phrases[i], encoded `batch` at a time.
std::vector<float> vae_phrase_codes(const VaeLayout& layout, const float* params, const std::vector<const float*>& phrases,
                                    int batch);

// The decoder's mean NLL per frame of phrases 1..K given z [K*B, Z] (row k*B + b).
template <typename T>
double vae_decode_nll(const VaeLayout& layout, const T* params, const T* x, int phrases, int batch, const T* z,
                      VaeWorkspace<T>& ws);

// What the decoder reads in place of its window [K*P + 1, B, c + Z] (each
// frame's values, then its phrase's z): a copy of the first K*P frames
// [K*P, B, c + Z] with other values, held constant in the backward pass
// (training's denoising and auto-conditioning, train/training_input.hpp), or
// null for the window itself. The encoder always reads the phrases as they are.
template <typename T>
using DecoderRead = std::function<const T*(const std::vector<T>& window)>;

// The whole loss, with z = mu + exp(logvar / 2) * eps, eps [K*B, Z] (null:
// z = mu, the posterior mean). With grads (accumulated +=), the backward pass
// through decoder, sample, posterior and encoder.
template <typename T>
VaeLoss vae_loss(const VaeLayout& layout, const T* params, const T* x, int phrases, int batch, const T* eps,
                 const VaeTerms& terms, VaeWorkspace<T>& ws, T* grads, const DecoderRead<T>& decoder_read = {});

}  // namespace chor::nn
