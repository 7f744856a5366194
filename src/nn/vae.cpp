#include "nn/vae.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <type_traits>

#include <fmt/format.h>

#include "common/errors.hpp"
#include "nn/blas.hpp"
#include "nn/lstm_kernels.hpp"

namespace chor::nn {

void VaeConfig::validate() const {
  decoder.validate();
  auto need = [](bool ok, const char* field, const std::string& what) {
    if (!ok) throw ParameterError(fmt::format("{}: {}", field, what));
  };
  need(decoder.condition > 0 && decoder.condition <= 4096, "--latent", "must be between 1 and 4096 values");
  need(encoder_hidden > 0 && encoder_hidden <= 8192, "--encoder-hidden", "must be between 1 and 8192 cells");
  need(phrase >= 2 && phrase <= 10000, "--phrase-seconds", "a phrase must be between 2 and 10000 frames");
}

VaeLayout make_vae_layout(const VaeConfig& config) {
  config.validate();
  VaeLayout L;
  L.config = config;
  L.decoder = make_layout(config.decoder);
  L.tensors = L.decoder.tensors;
  std::size_t offset = L.decoder.parameters;
  L.encoder = LstmShape{config.decoder.input, config.encoder_hidden};
  for (int d = 0; d < config.directions(); ++d)
    append_lstm_tensors(L.tensors, offset, d == 0 ? "encoder.fwd." : "encoder.bwd.", L.encoder);
  L.posterior = HeadShape{config.directions() * config.encoder_hidden, 2 * config.latent(), 1, false, 0, HeadKind::Mse};
  const std::size_t outputs = L.posterior.outputs();
  append_tensor(L.tensors, offset, "posterior.lin.weight", {outputs, static_cast<std::size_t>(L.posterior.hidden)});
  append_tensor(L.tensors, offset, "posterior.lin.bias", {outputs});
  L.parameters = offset;
  L.whole = L.decoder;
  L.whole.tensors = L.tensors;
  L.whole.parameters = L.parameters;
  return L;
}

std::size_t VaeLayout::encoder_offset(int direction) const {
  return tensors[decoder.tensors.size() + static_cast<std::size_t>(direction) * 6].offset;
}
std::size_t VaeLayout::posterior_offset() const {
  return tensors[decoder.tensors.size() + static_cast<std::size_t>(config.directions()) * 6].offset;
}

template <typename T>
void init_vae_parameters(const VaeLayout& L, std::uint64_t seed, std::vector<T>& params) {
  init_parameters(L.decoder, seed, params);
  params.resize(L.parameters);
  std::mt19937_64 rng(seed ^ 0x9e3779b97f4a7c15ull);
  auto fill = [&](std::size_t from, std::size_t to, double fan) {
    std::uniform_real_distribution<double> u(-1 / std::sqrt(fan), 1 / std::sqrt(fan));
    for (std::size_t i = from; i < to; ++i) params[i] = static_cast<T>(u(rng));
  };
  fill(L.encoder_offset(0), L.posterior_offset(), L.config.encoder_hidden);
  fill(L.posterior_offset(), L.parameters, L.posterior.hidden);
}

namespace {

// Direction d's W_hh packed for the AVX-512 time loops of this pass, or null where they do not apply.
template <typename T>
const T* encoder_panel(const VaeLayout& L, const T* params, int d, VaeWorkspace<T>& ws) {
  if constexpr (std::is_same_v<T, float>) {
    const int H = L.config.encoder_hidden;
    if (!kernels::applies(H)) return nullptr;
    ws.panels[d].resize(kernels::packed_size(H));
    kernels::pack_recurrent(L.encoder.weights(params + L.encoder_offset(d)).w_hh, H, ws.panels[d].data());
    return ws.panels[d].data();
  }
  return nullptr;
}

// Each phrase's frames as the encoder reads them, [P, K*B, c]: in time order
// and reversed (row k*B + b: phrase k of window b).
template <typename T>
void gather_phrases(const VaeLayout& L, const T* x, int phrases, int batch, VaeWorkspace<T>& ws) {
  const std::size_t P = L.config.phrase, c = L.config.decoder.input, rows = static_cast<std::size_t>(phrases) * batch;
  ws.phrases.resize(P * rows * c);
  ws.reversed.resize(P * rows * c);
  for (std::size_t k = 0; k < static_cast<std::size_t>(phrases); ++k)
    for (std::size_t p = 0; p < P; ++p)
      for (std::size_t b = 0; b < static_cast<std::size_t>(batch); ++b) {
        const T* frame = x + ((k * P + 1 + p) * batch + b) * c;
        const std::size_t row = k * batch + b;
        std::copy(frame, frame + c, ws.phrases.data() + (p * rows + row) * c);
        std::copy(frame, frame + c, ws.reversed.data() + ((P - 1 - p) * rows + row) * c);
      }
}

// The decoder's window: every frame's own values, and z of the phrase its row predicts.
template <typename T>
void decoder_window(const VaeLayout& L, const T* x, int phrases, int batch, const T* z, VaeWorkspace<T>& ws) {
  const std::size_t P = L.config.phrase, c = L.config.decoder.input, Z = L.config.latent(), w = c + Z;
  const std::size_t steps = P * phrases;
  ws.read.resize((steps + 1) * batch * w);
  for (std::size_t t = 0; t <= steps; ++t)
    for (std::size_t b = 0; b < static_cast<std::size_t>(batch); ++b) {
      T* out = ws.read.data() + (t * batch + b) * w;
      const T* own = x + (t * batch + b) * c;
      std::copy(own, own + c, out);
      const std::size_t k = std::min(t / P, static_cast<std::size_t>(phrases) - 1);  // the last frame is never read
      std::copy(z + (k * batch + b) * Z, z + (k * batch + b + 1) * Z, out + c);
    }
}

// ws.z = mu + exp(logvar / 2) * eps (eps null: mu).
template <typename T>
void sample_latent(const VaeLayout& L, std::size_t rows, const T* eps, VaeWorkspace<T>& ws) {
  const std::size_t Z = L.config.latent();
  ws.z.resize(rows * Z);
  for (std::size_t r = 0; r < rows; ++r)
    for (std::size_t j = 0; j < Z; ++j) {
      const T mu = ws.stats[r * 2 * Z + j], lv = ws.stats[r * 2 * Z + Z + j];
      ws.z[r * Z + j] = eps ? mu + std::exp(lv / 2) * eps[r * Z + j] : mu;
    }
}

// The KL term's value (per phrase, raw and with free bits) and, with dstats,
// its gradient (scaled by `scale`) added to dstats.
template <typename T>
std::pair<double, double> kl_term(const VaeLayout& L, std::size_t rows, double free_bits, double scale, T* dstats,
                                  const std::vector<T>& stats) {
  const std::size_t Z = L.config.latent();
  double raw = 0, kept = 0;
  for (std::size_t j = 0; j < Z; ++j) {
    double kl = 0;
    for (std::size_t r = 0; r < rows; ++r) {
      const double mu = stats[r * 2 * Z + j], lv = stats[r * 2 * Z + Z + j];
      kl += 0.5 * (mu * mu + std::exp(lv) - 1 - lv);
    }
    kl /= static_cast<double>(rows);
    raw += kl;
    kept += std::max(kl, free_bits);
    if (!dstats || kl < free_bits) continue;  // under its free bits: no gradient
    for (std::size_t r = 0; r < rows; ++r) {
      const double mu = stats[r * 2 * Z + j], lv = stats[r * 2 * Z + Z + j];
      dstats[r * 2 * Z + j] += static_cast<T>(scale / static_cast<double>(rows) * mu);
      dstats[r * 2 * Z + Z + j] += static_cast<T>(scale / static_cast<double>(rows) * 0.5 * (std::exp(lv) - 1));
    }
  }
  return {raw, kept};
}

// d loss / d(mu, logvar) through the sample: dz summed over each phrase's decoder rows.
template <typename T>
void latent_backward(const VaeLayout& L, int phrases, int batch, const T* eps, VaeWorkspace<T>& ws) {
  const std::size_t P = L.config.phrase, c = L.config.decoder.input, Z = L.config.latent(), w = c + Z;
  for (std::size_t k = 0; k < static_cast<std::size_t>(phrases); ++k)
    for (std::size_t b = 0; b < static_cast<std::size_t>(batch); ++b) {
      const std::size_t r = k * batch + b;
      for (std::size_t j = 0; j < Z; ++j) {
        T dz = 0;
        for (std::size_t t = k * P; t < (k + 1) * P; ++t) dz += ws.dread[(t * batch + b) * w + c + j];
        ws.dstats[r * 2 * Z + j] += dz;
        if (eps) ws.dstats[r * 2 * Z + Z + j] += dz * eps[r * Z + j] * std::exp(ws.stats[r * 2 * Z + Z + j] / 2) / 2;
      }
    }
}

// The posterior's linear layer and the encoder, backwards from ws.dstats.
template <typename T>
void encoder_backward(const VaeLayout& L, const T* params, int rows, VaeWorkspace<T>& ws, T* grads) {
  const int He = L.config.encoder_hidden, D = L.config.directions();
  HeadWeights<T> pg = head_weights(L.posterior, grads + L.posterior_offset());
  ws.dsummary.resize(static_cast<std::size_t>(rows) * D * He);
  head_project_backward(L.posterior, head_weights(L.posterior, params + L.posterior_offset()), ws.summary.data(),
                        ws.dstats.data(), rows, pg, ws.dsummary.data());
  // The encoder's outputs but the last feed nothing: their gradient is zero (written once, never changed).
  const std::size_t outputs = static_cast<std::size_t>(L.config.phrase) * rows * He;
  if (ws.zeros.size() != outputs) ws.zeros.assign(outputs, T(0));
  ws.dlast.resize(static_cast<std::size_t>(rows) * He);
  for (int d = 0; d < D; ++d) {
    for (int r = 0; r < rows; ++r)
      std::copy_n(ws.dsummary.data() + (static_cast<std::size_t>(r) * D + d) * He, He,
                  ws.dlast.data() + static_cast<std::size_t>(r) * He);
    LstmWeights<T> g = L.encoder.weights(grads + L.encoder_offset(d));
    lstm_backward<T>(L.encoder, L.encoder.weights(params + L.encoder_offset(d)),
                     d == 0 ? ws.phrases.data() : ws.reversed.data(), d == 0 ? ws.forwards : ws.backwards,
                     ws.zeros.data(), ws.dlast.data(), nullptr, g, nullptr, nullptr, nullptr, ws.scratch,
                     ws.panels[d].empty() ? nullptr : ws.panels[d].data());
  }
}

}  // namespace

template <typename T>
void vae_encode(const VaeLayout& L, const T* params, const T* x, int phrases, int batch, VaeWorkspace<T>& ws) {
  const int rows = phrases * batch, He = L.config.encoder_hidden, D = L.config.directions();
  gather_phrases(L, x, phrases, batch, ws);
  ws.summary.resize(static_cast<std::size_t>(rows) * D * He);
  for (int d = 0; d < D; ++d) {
    LstmActivations<T>& acts = d == 0 ? ws.forwards : ws.backwards;
    lstm_forward<T>(L.encoder, L.encoder.weights(params + L.encoder_offset(d)),
                    d == 0 ? ws.phrases.data() : ws.reversed.data(), L.config.phrase, rows, nullptr, nullptr, acts,
                    encoder_panel(L, params, d, ws));
    for (int r = 0; r < rows; ++r)
      std::copy_n(acts.last_hidden() + static_cast<std::size_t>(r) * He, He,
                  ws.summary.data() + (static_cast<std::size_t>(r) * D + d) * He);
  }
  ws.stats.resize(static_cast<std::size_t>(rows) * L.posterior.outputs());
  head_project(L.posterior, head_weights(L.posterior, params + L.posterior_offset()), ws.summary.data(), rows,
               ws.stats.data());
}

template <typename T>
double vae_decode_nll(const VaeLayout& L, const T* params, const T* x, int phrases, int batch, const T* z,
                      VaeWorkspace<T>& ws) {
  decoder_window(L, x, phrases, batch, z, ws);
  return model_loss<T>(L.decoder, params, ws.read.data(), L.config.phrase * phrases, batch, ws.decoder, nullptr);
}

template <typename T>
VaeLoss vae_loss(const VaeLayout& L, const T* params, const T* x, int phrases, int batch, const T* eps,
                 const VaeTerms& terms, VaeWorkspace<T>& ws, T* grads, const DecoderRead<T>& decoder_read) {
  const int rows = phrases * batch, steps = L.config.phrase * phrases;
  vae_encode(L, params, x, phrases, batch, ws);
  sample_latent(L, static_cast<std::size_t>(rows), eps, ws);
  decoder_window(L, x, phrases, batch, ws.z.data(), ws);
  if (grads) ws.dread.resize(static_cast<std::size_t>(steps) * batch * L.decoder.config.read_width());
  const T* read = decoder_read ? decoder_read(ws.read) : nullptr;
  VaeLoss out;
  out.nll = model_loss<T>(L.decoder, params, ws.read.data(), steps, batch, ws.decoder, grads, nullptr, read, nullptr,
                          {}, grads ? ws.dread.data() : nullptr);
  const double scale = terms.beta / L.config.phrase;
  if (grads) ws.dstats.assign(ws.stats.size(), T(0));
  const auto [raw, kept] = kl_term(L, static_cast<std::size_t>(rows), terms.free_bits, scale,
                                   grads ? ws.dstats.data() : nullptr, ws.stats);
  out.kl = raw;
  out.loss = out.nll + scale * kept;
  if (!grads) return out;
  latent_backward(L, phrases, batch, eps, ws);
  encoder_backward(L, params, rows, ws, grads);
  return out;
}

std::vector<float> vae_phrase_codes(const VaeLayout& L, const float* params, const std::vector<const float*>& phrases,
                                    int batch) {
  const std::size_t P = L.config.phrase, c = L.config.decoder.input, Z = L.config.latent();
  std::vector<float> codes(phrases.size() * Z), x;
  VaeWorkspace<float> ws;
  for (std::size_t first = 0; first < phrases.size(); first += static_cast<std::size_t>(batch)) {
    const std::size_t count = std::min(phrases.size() - first, static_cast<std::size_t>(batch));
    x.assign((P + 1) * count * c, 0.f);  // frame 0, the decoder's context, is not encoded
    for (std::size_t b = 0; b < count; ++b)
      for (std::size_t p = 0; p < P; ++p)
        std::copy_n(phrases[first + b] + p * c, c, x.data() + ((p + 1) * count + b) * c);
    vae_encode(L, params, x.data(), 1, static_cast<int>(count), ws);
    for (std::size_t b = 0; b < count; ++b)
      std::copy_n(ws.stats.data() + b * 2 * Z, Z, codes.data() + (first + b) * Z);
  }
  return codes;
}

#define CHOR_INSTANTIATE_VAE(T)                                                                                      \
  template void init_vae_parameters<T>(const VaeLayout&, std::uint64_t, std::vector<T>&);                           \
  template void vae_encode<T>(const VaeLayout&, const T*, const T*, int, int, VaeWorkspace<T>&);                    \
  template double vae_decode_nll<T>(const VaeLayout&, const T*, const T*, int, int, const T*, VaeWorkspace<T>&);    \
  template VaeLoss vae_loss<T>(const VaeLayout&, const T*, const T*, int, int, const T*, const VaeTerms&,           \
                               VaeWorkspace<T>&, T*, const DecoderRead<T>&);
CHOR_INSTANTIATE_VAE(float)
CHOR_INSTANTIATE_VAE(double)

}  // namespace chor::nn
