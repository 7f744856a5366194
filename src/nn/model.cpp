#include "nn/model.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <utility>
#include <type_traits>

#include <fmt/format.h>

#include "common/errors.hpp"
#include "nn/lstm_kernels.hpp"

namespace chor::nn {

void ModelConfig::validate() const {
  auto need = [](bool ok, const char* field, const std::string& what) {
    if (!ok) throw ParameterError(fmt::format("{}: {}", field, what));
  };
  need(input > 0, "input", "a frame needs at least one value");
  need(layers > 0, "layers", "the model needs at least one LSTM layer");
  need(hidden > 0, "hidden", "an LSTM layer needs at least one cell");
  need(mixtures > 0, "mixtures", "the MDN needs at least one component");
  need(sigma_min > 0 && std::isfinite(sigma_min), "sigma_min", "must be positive");
  need(static_cast<double>(hidden) * hidden * layers < 2e9, "hidden", "model too large");
}

ModelLayout make_layout(const ModelConfig& config) {
  config.validate();
  ModelLayout L;
  L.config = config;
  std::size_t offset = 0;
  auto add = [&](std::string name, std::vector<std::size_t> shape) {
    std::size_t size = 1;
    for (std::size_t d : shape) size *= d;
    L.tensors.push_back({std::move(name), std::move(shape), offset, size});
    offset += size;
  };
  const std::size_t H = config.hidden;
  for (int l = 0; l < config.layers; ++l) {
    const LstmShape s{l == 0 ? config.input : config.hidden, config.hidden};
    L.lstm.push_back(s);
    const std::string p = fmt::format("rnn.layers.{}.", l);
    // The order LstmShape::weights lays them out in.
    add(p + "weight_ih", {4 * H, static_cast<std::size_t>(s.input)});
    add(p + "weight_hh", {4 * H, H});
    add(p + "bias", {4 * H});
    add(p + "w_ci", {H});
    add(p + "w_cf", {H});
    add(p + "w_co", {H});
  }
  L.head = HeadShape{config.hidden, config.input, config.mixtures, config.diagonal_sigma, std::log(config.sigma_min),
                     config.head};
  add("head.lin.weight", {static_cast<std::size_t>(L.head.outputs()), H});
  add("head.lin.bias", {static_cast<std::size_t>(L.head.outputs())});
  L.parameters = offset;
  return L;
}

std::size_t ModelLayout::lstm_offset(int layer) const { return tensors[static_cast<std::size_t>(layer) * 6].offset; }
std::size_t ModelLayout::head_offset() const { return tensors[lstm.size() * 6].offset; }

const TensorInfo* ModelLayout::find(const std::string& name) const {
  for (const TensorInfo& t : tensors)
    if (t.name == name) return &t;
  return nullptr;
}

template <typename T>
void init_parameters(const ModelLayout& layout, std::uint64_t seed, std::vector<T>& params) {
  params.assign(layout.parameters, T(0));
  std::mt19937_64 rng(seed);
  const double k = 1.0 / std::sqrt(static_cast<double>(layout.config.hidden));
  std::uniform_real_distribution<double> u(-k, k);
  for (T& p : params) p = static_cast<T>(u(rng));
}

namespace {

// Each layer's W_hh in the AVX-512 loop's layout, or none where it does not
// apply; with fixed weights, W_ih too.
template <typename T>
std::pair<const T*, const T*> packed_weights(const ModelLayout& L, const T* params, int layer, ModelWorkspace<T>& ws) {
  if constexpr (std::is_same_v<T, float>) {
    const int H = L.config.hidden, input = L.lstm[layer].input;
    if (!kernels::applies(H)) return {nullptr, nullptr};
    std::vector<T>& hh = ws.packed_w_hh[layer];
    std::vector<T>& ih = ws.packed_w_ih[layer];
    const bool fresh = ws.weights_fixed && ws.packed_for == params && !hh.empty();
    if (!fresh) {
      const LstmWeights<T> w = L.lstm[layer].weights(const_cast<T*>(params) + L.lstm_offset(layer));
      hh.resize(kernels::packed_size(H));
      kernels::pack_recurrent(w.w_hh, H, hh.data());
      if (ws.weights_fixed) {
        ih.resize(kernels::packed_input_size(input, H));
        kernels::pack_input(w.w_ih, input, H, ih.data());
      } else {
        ih.clear();
      }
    }
    return {hh.data(), ih.empty() ? nullptr : ih.data()};
  }
  return {nullptr, nullptr};
}

// Whether this pass runs in bf16, packing the weights as its layout needs.
template <typename T>
bool pack_bf16_weights(const ModelLayout& L, const T* params, ModelWorkspace<T>& ws) {
  if constexpr (std::is_same_v<T, float>) {
    if (!ws.bf16 || !kernels::bf16_available() || !kernels::applies(L.config.hidden)) return false;
    const int layers = static_cast<int>(L.lstm.size()), H = L.config.hidden;
    const bool fresh = ws.weights_fixed && ws.packed_for == params && ws.bf16_w_hh.size() == L.lstm.size();
    if (fresh) return true;
    ws.bf16_w_hh.resize(layers);
    ws.bf16_w_ih.resize(layers);
    for (int l = 0; l < layers; ++l) {
      const LstmWeights<T> w = L.lstm[l].weights(const_cast<T*>(params) + L.lstm_offset(l));
      ws.bf16_w_hh[l].resize(kernels::packed_bf16_size(H, H));
      kernels::pack_bf16(w.w_hh, H, H, ws.bf16_w_hh[l].data());
      ws.bf16_w_ih[l].resize(kernels::packed_bf16_size(L.lstm[l].input, H));
      kernels::pack_bf16(w.w_ih, L.lstm[l].input, H, ws.bf16_w_ih[l].data());
    }
    return true;
  }
  return false;
}

// One generation step of the whole stack and the head in one OpenMP region (every layer's
// weights packed, W_ih included); false where that does not apply.
template <typename T>
bool single_step_in_one_region(const ModelLayout& L, const T* params, const T* x, int batch, ModelWorkspace<T>& ws,
                               const RecurrentState<T>* state) {
  if constexpr (std::is_same_v<T, float>) {
    const int layers = static_cast<int>(L.lstm.size());
    static thread_local std::vector<LstmWeights<float>> weights;
    static thread_local std::vector<kernels::ForwardLayer> plan;
    weights.resize(layers);
    plan.resize(layers);
    for (int l = 0; l < layers; ++l) {
      const auto [hh, ih] = packed_weights(L, params, l, ws);
      if (!hh || !ih) return false;
      weights[l] = L.lstm[l].weights(const_cast<T*>(params) + L.lstm_offset(l));
      const bool carry = state && !state->h.empty();
      lstm_begin(1, batch, L.config.hidden, carry ? state->h[l].data() : nullptr,
                 carry ? state->c[l].data() : nullptr, ws.layers[l]);
      plan[l] = {&weights[l], hh, ih, L.lstm[l].input, L.config.hidden, &ws.layers[l],
                 l == 0 ? x : ws.layers[l - 1].outputs()};
    }
    // The head's product in the same region: one thread start a frame.
    const HeadWeights<T> head = head_weights(L.head, const_cast<T*>(params) + L.head_offset());
    ws.z.resize(static_cast<std::size_t>(batch) * L.head.outputs());
    const kernels::LinearProduct head_product{head.weight, head.bias, L.head.outputs(), L.config.hidden, batch,
                                              ws.layers[layers - 1].outputs(), ws.z.data()};
    kernels::forward_layers(plan.data(), layers, &head_product);
    return true;
  }
  return false;
}

// ---------------------------------------------------------------- dropout between layers

// Whether `d` masks anything; throws unless its masks fit the stack and the window.
template <typename T>
bool dropping(const ModelLayout& L, const LayerDropout<T>* d, int steps, int batch) {
  if (!d || d->masks.empty()) return false;
  const std::size_t n = static_cast<std::size_t>(steps) * batch * L.config.hidden;
  if (d->masks.size() + 1 != L.lstm.size())
    throw std::invalid_argument(fmt::format("dropout: {} masks for {} layers (one for each layer below the top)",
                                            d->masks.size(), L.lstm.size()));
  for (const std::vector<T>& m : d->masks)
    if (m.size() != n)
      throw std::invalid_argument(fmt::format("dropout: a mask of {} values, not T x B x H = {}", m.size(), n));
  return true;
}

// What layer l read in the forward pass: the window, or the outputs of the layer below (times its mask).
template <typename T>
const T* layer_input(const T* x, int l, const ModelWorkspace<T>& ws, bool dropped) {
  if (l == 0) return x;
  return dropped ? ws.dropped[l - 1].data() : ws.layers[l - 1].outputs();
}

// out = h * mask, elementwise (out may be h): a layer's outputs on the way up,
// the gradient flowing down to them on the way back.
template <typename T>
void mask_values(const T* h, const std::vector<T>& mask, T* out) {
  for (std::size_t i = 0; i < mask.size(); ++i) out[i] = h[i] * mask[i];
}

// ---------------------------------------------------------------- the stack forward

// Whether it applied `dropout` (masks given, and checked to fit).
template <typename T>
bool forward(const ModelLayout& L, const T* params, const T* x, int steps, int batch, ModelWorkspace<T>& ws,
             RecurrentState<T>* state, const LayerDropout<T>* dropout) {
  const int layers = static_cast<int>(L.lstm.size()), H = L.config.hidden;
  ws.layers.resize(layers);
  ws.scratch.resize(layers);
  ws.packed_w_hh.resize(layers);
  ws.packed_w_ih.resize(layers);
  const bool carry = state && !state->h.empty();
  const bool dropped = dropping(L, dropout, steps, batch);
  const bool bf16 = pack_bf16_weights(L, params, ws);
  const bool stepped = !bf16 && !dropped && steps == 1 && ws.weights_fixed &&
                       single_step_in_one_region(L, params, x, batch, ws, state);
  if (dropped) ws.dropped.resize(layers - 1);
  for (int l = 0; l < layers && !stepped; ++l) {
    if (dropped && l > 0) {
      ws.dropped[l - 1].resize(dropout->masks[l - 1].size());
      mask_values(ws.layers[l - 1].outputs(), dropout->masks[l - 1], ws.dropped[l - 1].data());
    }
    const T* in = layer_input(x, l, ws, dropped);
    if constexpr (std::is_same_v<T, float>) {
      if (bf16) {
        lstm_forward_bf16(L.lstm[l], L.lstm[l].weights(const_cast<T*>(params) + L.lstm_offset(l)), in, steps, batch,
                          carry ? state->h[l].data() : nullptr, carry ? state->c[l].data() : nullptr, ws.layers[l],
                          ws.bf16_w_hh[l].data(), ws.bf16_w_ih[l].data());
        continue;
      }
    }
    // Windows project all their inputs in one GEMM (single steps took the region above).
    lstm_forward(L.lstm[l], L.lstm[l].weights(const_cast<T*>(params) + L.lstm_offset(l)), in, steps, batch,
                 carry ? state->h[l].data() : nullptr, carry ? state->c[l].data() : nullptr, ws.layers[l],
                 packed_weights(L, params, l, ws).first);
  }
  ws.packed_for = params;
  if (!stepped) {
    const HeadWeights<T> head = head_weights(L.head, const_cast<T*>(params) + L.head_offset());
    ws.z.resize(static_cast<std::size_t>(steps) * batch * L.head.outputs());
    head_project(L.head, head, ws.layers[layers - 1].outputs(), steps * batch, ws.z.data());
  }
  if (!state) return dropped;
  state->h.resize(layers);
  state->c.resize(layers);
  const std::size_t n = static_cast<std::size_t>(batch) * H;
  for (int l = 0; l < layers; ++l) {
    state->h[l].assign(ws.layers[l].last_hidden(), ws.layers[l].last_hidden() + n);
    state->c[l].assign(ws.layers[l].last_cell(), ws.layers[l].last_cell() + n);
  }
  return dropped;
}

}  // namespace

template <typename T>
void model_forward(const ModelLayout& L, const T* params, const T* x, int steps, int batch, ModelWorkspace<T>& ws,
                   RecurrentState<T>* state) {
  forward<T>(L, params, x, steps, batch, ws, state, nullptr);
}

template <typename T>
double model_loss(const ModelLayout& L, const T* params, const T* x, int steps, int batch, ModelWorkspace<T>& ws,
                  T* grads, RecurrentState<T>* state, const T* input, const LayerDropout<T>* dropout) {
  const int layers = static_cast<int>(L.lstm.size()), c = L.config.input, H = L.config.hidden;
  const int rows = steps * batch;
  auto w_of = [&](const T* base, int l) { return L.lstm[l].weights(const_cast<T*>(base) + L.lstm_offset(l)); };
  const T* read = input ? input : x;  // what the network reads: x[0..T-1] or its noisy copy
  const bool dropped = forward(L, params, read, steps, batch, ws, state, dropout);
  const HeadWeights<T> head = head_weights(L.head, const_cast<T*>(params) + L.head_offset());
  const T* top = ws.layers[layers - 1].outputs();
  const T* target = x + static_cast<std::size_t>(batch) * c;  // x[1..T]
  if (L.config.delta) {
    // N(x_{t+1} | x_t + mu, sigma) = N(x_{t+1} - x_t | mu, sigma): the same loss on the motion.
    ws.target.resize(static_cast<std::size_t>(rows) * c);
    for (std::size_t i = 0; i < ws.target.size(); ++i) ws.target[i] = target[i] - read[i];
    target = ws.target.data();
  }
  const double scale = 1.0 / rows;
  if (grads) ws.dz.resize(ws.z.size());
  T* dz = grads ? ws.dz.data() : nullptr;
  const double nll = (L.head.kind == HeadKind::Mdn ? mdn_nll(L.head, ws.z.data(), target, rows, dz, scale)
                                                   : mse_loss(L.head, ws.z.data(), target, rows, dz, scale)) *
                     scale;
  if (!grads) return nll;
  // backward: head, then the stack from the top
  HeadWeights<T> head_grads = head_weights(L.head, grads + L.head_offset());
  ws.dtop.resize(static_cast<std::size_t>(rows) * H);
  head_project_backward(L.head, head, top, ws.dz.data(), rows, head_grads, ws.dtop.data());
  if (ws.gradients_ready) ws.gradients_ready(L.head_offset());
  for (int l = layers - 1; l >= 0; --l) {
    const T* in = layer_input(read, l, ws, dropped);
    LstmWeights<T> g = w_of(grads, l);
    T* dx = nullptr;
    if (l > 0) {
      ws.dlayer.resize(static_cast<std::size_t>(rows) * H);
      dx = ws.dlayer.data();
    }
    // One scratch for every layer: the backward pass visits them one at a time.
    lstm_backward<T>(L.lstm[l], w_of(params, l), in, ws.layers[l], ws.dtop.data(), nullptr, nullptr, g, dx, nullptr,
                     nullptr, ws.scratch[0], ws.packed_w_hh[l].empty() ? nullptr : ws.packed_w_hh[l].data());
    if (ws.gradients_ready) ws.gradients_ready(L.lstm_offset(l));
    if (!dx) continue;
    // dx is the gradient of what layer l read: through the mask to the outputs of the layer below.
    if (dropped) mask_values(dx, dropout->masks[l - 1], dx);
    std::swap(ws.dtop, ws.dlayer);
  }
  return nll;
}

template <typename T>
const std::vector<T>& point_predictions(const ModelLayout& L, const T* x, int steps, int batch, ModelWorkspace<T>& ws) {
  const std::size_t n = static_cast<std::size_t>(steps) * batch * L.config.input;
  ws.prediction.resize(n);
  point_prediction(L.head, ws.z.data(), steps * batch, ws.prediction.data());
  if (L.config.delta)
    for (std::size_t i = 0; i < n; ++i) ws.prediction[i] += x[i];
  return ws.prediction;
}

namespace {

// The component drawn from softmax(logits / temperature) by inverse CDF at
// u in [0, 1), or the heaviest one. Two passes over the logits instead of a
// buffer: nothing is allocated per frame.
template <typename T>
double log_sigma(const HeadShape& s, const T* z, int k, int d) {
  const int sv = s.sigma_values();
  return std::max<double>(z[s.mixtures + k * sv + (sv == 1 ? 0 : d)], s.log_sigma_min);
}

// Component k's log weight, up to a constant: its logit over the weights'
// temperature, then its whole density tempered (SamplingControls).
template <typename T>
double tempered_logit(const HeadShape& s, const T* z, int k, const SamplingControls& ctl) {
  const double tau = ctl.component_temperature;
  double logit = z[k] / (ctl.temperature * tau);
  if (tau != 1) {
    double log_volume = 0;  // sum of the component's log sigmas over every dimension
    for (int d = 0; d < s.dims; ++d) log_volume += log_sigma(s, z, k, d);
    logit += (1 - 1 / tau) * log_volume;
  }
  return logit;
}

template <typename T, typename Uniform>
int pick_component(const HeadShape& s, const T* z, const SamplingControls& ctl, Uniform uniform) {
  const int m = s.mixtures;
  int k = 0;
  if (ctl.most_likely) {
    for (int j = 1; j < m; ++j)
      if (z[j] > z[k]) k = j;
    return k;
  }
  double top = tempered_logit(s, z, 0, ctl);
  for (int j = 1; j < m; ++j) top = std::max(top, tempered_logit(s, z, j, ctl));
  auto weight = [&](int j) { return std::exp(tempered_logit(s, z, j, ctl) - top); };
  double sum = 0;
  for (int j = 0; j < m; ++j) sum += weight(j);
  double u = uniform(sum);
  for (k = 0; k < m - 1; ++k) {
    const double w = weight(k);
    if (u < w) break;
    u -= w;
  }
  return k;
}

// Component k's mean plus its sigma (scaled) times normal(d) in every dimension d.
template <typename T, typename Normal>
void draw_component(const HeadShape& s, const T* z, int k, const SamplingControls& ctl, Normal normal, T* out) {
  const int m = s.mixtures, c = s.dims;
  const T* mu = z + m + m * s.sigma_values() + k * c;
  if (ctl.most_likely) {
    std::copy(mu, mu + c, out);
    return;
  }
  const double scale = ctl.sigma_scale * std::sqrt(ctl.component_temperature);
  for (int d = 0; d < c; ++d) out[d] = static_cast<T>(mu[d] + scale * std::exp(log_sigma(s, z, k, d)) * normal(d));
}

}  // namespace

template <typename T>
void sample_frame(const HeadShape& s, const T* z, const SamplingControls& ctl, std::mt19937_64& rng, T* out) {
  if (s.kind == HeadKind::Mse) {
    std::copy(z, z + s.dims, out);
    return;
  }
  const int k = pick_component(s, z, ctl, [&](double sum) {
    return std::uniform_real_distribution<double>(0, sum)(rng);
  });
  std::normal_distribution<double> normal(0, 1);
  draw_component(s, z, k, ctl, [&](int) { return normal(rng); }, out);
}

template <typename T>
void sample_frame(const HeadShape& s, const T* z, const SamplingControls& ctl, const SamplingNoise& noise, T* out) {
  if (s.kind == HeadKind::Mse) {
    std::copy(z, z + s.dims, out);
    return;
  }
  const int k = pick_component(s, z, ctl, [&](double sum) { return noise.component_uniform() * sum; });
  const double* normals = noise.normals();
  draw_component(s, z, k, ctl, [&](int d) { return normals[d]; }, out);
}

double sigma_factor_at(const std::vector<SigmaKey>& schedule, double seconds, bool repeat) {
  if (schedule.empty()) return 1;
  if (repeat && schedule.back().seconds > 0) seconds = std::fmod(seconds, schedule.back().seconds);
  if (seconds <= schedule.front().seconds) return schedule.front().factor;
  for (std::size_t i = 1; i < schedule.size(); ++i) {
    const SigmaKey &a = schedule[i - 1], &b = schedule[i];
    if (seconds < b.seconds) return a.factor + (b.factor - a.factor) * (seconds - a.seconds) / (b.seconds - a.seconds);
  }
  return schedule.back().factor;
}

SamplingNoise::SamplingNoise(int dims, double frames, std::mt19937_64& rng)
    : rho_(std::exp(-1 / frames)), drive_(std::sqrt(1 - rho_ * rho_)),
      // Var of the second filter's output, for unit-variance input to the first: (1 + rho^2) / (1 - rho^2).
      scale_(std::sqrt((1 - rho_ * rho_) / (1 + rho_ * rho_))), first_(1 + dims), second_(1 + dims), out_(1 + dims) {
  if (!(frames > 0) || !std::isfinite(frames)) throw std::invalid_argument("SamplingNoise: frames must be positive");
  // Start in the filters' stationary state: run them for ten time constants.
  const int warm = static_cast<int>(std::ceil(10 * frames));
  for (int t = 0; t < warm; ++t) advance(rng);
}

void SamplingNoise::advance(std::mt19937_64& rng) {
  std::normal_distribution<double> normal(0, 1);
  for (std::size_t i = 0; i < out_.size(); ++i) {
    first_[i] = rho_ * first_[i] + drive_ * normal(rng);
    second_[i] = rho_ * second_[i] + drive_ * first_[i];
    out_[i] = scale_ * second_[i];
  }
}

double SamplingNoise::component_uniform() const {
  // The normal CDF of the component's number, kept inside (0, 1).
  const double u = 0.5 * std::erfc(-out_[0] / std::sqrt(2.0));
  return std::clamp(u, 1e-12, 1 - 1e-12);
}

template void model_forward<float>(const ModelLayout&, const float*, const float*, int, int, ModelWorkspace<float>&,
                                   RecurrentState<float>*);
template void model_forward<double>(const ModelLayout&, const double*, const double*, int, int,
                                    ModelWorkspace<double>&, RecurrentState<double>*);
template void sample_frame<float>(const HeadShape&, const float*, const SamplingControls&, std::mt19937_64&, float*);
template void sample_frame<double>(const HeadShape&, const double*, const SamplingControls&, std::mt19937_64&,
                                   double*);
template void sample_frame<float>(const HeadShape&, const float*, const SamplingControls&, const SamplingNoise&,
                                  float*);
template void sample_frame<double>(const HeadShape&, const double*, const SamplingControls&, const SamplingNoise&,
                                   double*);
template const std::vector<float>& point_predictions<float>(const ModelLayout&, const float*, int, int,
                                                            ModelWorkspace<float>&);
template const std::vector<double>& point_predictions<double>(const ModelLayout&, const double*, int, int,
                                                              ModelWorkspace<double>&);
template void init_parameters<float>(const ModelLayout&, std::uint64_t, std::vector<float>&);
template void init_parameters<double>(const ModelLayout&, std::uint64_t, std::vector<double>&);
template double model_loss<float>(const ModelLayout&, const float*, const float*, int, int, ModelWorkspace<float>&,
                                  float*, RecurrentState<float>*, const float*, const LayerDropout<float>*);
template double model_loss<double>(const ModelLayout&, const double*, const double*, int, int,
                                   ModelWorkspace<double>&, double*, RecurrentState<double>*, const double*,
                                   const LayerDropout<double>*);

}  // namespace chor::nn
