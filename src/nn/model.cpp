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
#include "nn/packed_model.hpp"

namespace chor::nn {

namespace {
constexpr int kMaxCondition = 100000;
}  // namespace

void ModelConfig::validate() const {
  auto need = [](bool ok, const char* field, const std::string& what) {
    if (!ok) throw ParameterError(fmt::format("{}: {}", field, what));
  };
  need(input > 0, "input", "a frame needs at least one value");
  need(condition >= 0 && condition <= kMaxCondition, "condition",
       fmt::format("must be between 0 and {} values a frame", kMaxCondition));
  need(layers > 0, "layers", "the model needs at least one LSTM layer");
  need(hidden > 0, "hidden", "an LSTM layer needs at least one cell");
  need(mixtures > 0, "mixtures", "the MDN needs at least one component");
  need(sigma_min > 0 && std::isfinite(sigma_min), "sigma_min", "must be positive");
  need(static_cast<double>(hidden) * hidden * layers < 2e9, "hidden", "model too large");
  need(4.0 * hidden * (static_cast<double>(input) + condition) < 2e9, condition > 0 ? "condition" : "input",
       "layer 0's W_ih [4 hidden, input + condition] too large");
}

void append_tensor(std::vector<TensorInfo>& tensors, std::size_t& offset, std::string name,
                   std::vector<std::size_t> shape) {
  std::size_t size = 1;
  for (std::size_t d : shape) size *= d;
  tensors.push_back({std::move(name), std::move(shape), offset, size});
  offset += size;
}

void append_lstm_tensors(std::vector<TensorInfo>& tensors, std::size_t& offset, const std::string& prefix,
                         const LstmShape& s) {
  const std::size_t H = s.hidden;
  append_tensor(tensors, offset, prefix + "weight_ih", {4 * H, static_cast<std::size_t>(s.input)});
  append_tensor(tensors, offset, prefix + "weight_hh", {4 * H, H});
  append_tensor(tensors, offset, prefix + "bias", {4 * H});
  for (const char* peephole : {"w_ci", "w_cf", "w_co"}) append_tensor(tensors, offset, prefix + peephole, {H});
}

ModelLayout make_layout(const ModelConfig& config) {
  config.validate();
  ModelLayout L;
  L.config = config;
  std::size_t offset = 0;
  for (int l = 0; l < config.layers; ++l) {
    L.lstm.push_back(LstmShape{l == 0 ? config.read_width() : config.hidden, config.hidden});
    append_lstm_tensors(L.tensors, offset, fmt::format("rnn.layers.{}.", l), L.lstm.back());
  }
  // The head predicts the frame's own values only: never the condition.
  L.head = HeadShape{config.hidden, config.input, config.mixtures, config.diagonal_sigma, std::log(config.sigma_min),
                     config.head};
  const std::size_t H = config.hidden, outputs = L.head.outputs();
  append_tensor(L.tensors, offset, "head.lin.weight", {outputs, H});
  append_tensor(L.tensors, offset, "head.lin.bias", {outputs});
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

// ---------------------------------------------------------------- the stack forward, both kinds

// Layer l's initial state from `state`, or null (zeros).
template <typename T>
const T* initial_h(const RecurrentState<T>* state, int l) {
  return state && !state->h.empty() ? state->h[l].data() : nullptr;
}
template <typename T>
const T* initial_c(const RecurrentState<T>* state, int l) {
  return state && !state->c.empty() ? state->c[l].data() : nullptr;
}

// Every layer's final state into `state` (if any).
template <typename T>
void keep_final_state(const ModelLayout& L, int batch, const ModelWorkspace<T>& ws, RecurrentState<T>* state) {
  if (!state) return;
  const std::size_t layers = L.lstm.size(), n = static_cast<std::size_t>(batch) * L.config.hidden;
  state->h.resize(layers);
  state->c.resize(layers);
  for (std::size_t l = 0; l < layers; ++l) {
    state->h[l].assign(ws.layers[l].last_hidden(), ws.layers[l].last_hidden() + n);
    state->c[l].assign(ws.layers[l].last_cell(), ws.layers[l].last_cell() + n);
  }
}

// A training pass's W_hh of layer l for the AVX-512 loops (both directions),
// or null where they do not apply.
template <typename T>
const T* pack_recurrent_for_pass(const ModelLayout& L, const LstmWeights<const T>& w, int l, ModelWorkspace<T>& ws) {
  if constexpr (std::is_same_v<T, float>) {
    const int H = L.config.hidden;
    if (!kernels::applies(H)) return nullptr;
    std::vector<T>& panel = ws.recurrent_panels[l];
    panel.resize(kernels::packed_size(H));
    kernels::pack_recurrent(w.w_hh, H, panel.data());
    return panel.data();
  }
  return nullptr;
}

// W_ih and W_hh of layer l as bf16 panels for the pass's forward time loop.
void pack_bf16_for_pass(const ModelLayout& L, const LstmWeights<const float>& w, int l, ModelWorkspace<float>& ws) {
  const int H = L.config.hidden, input = L.lstm[l].input;
  for (auto* panels : {&ws.bf16_recurrent, &ws.bf16_input, &ws.bf16_recurrent_t}) panels->resize(L.lstm.size());
  ws.bf16_recurrent[l].resize(kernels::packed_bf16_size(H, H));
  ws.bf16_input[l].resize(kernels::packed_bf16_size(input, H));
  ws.bf16_recurrent_t[l].resize(kernels::packed_recurrent_bf16_size(H));
  kernels::pack_bf16(w.w_hh, H, H, ws.bf16_recurrent[l].data());
  kernels::pack_bf16(w.w_ih, input, H, ws.bf16_input[l].data());
  kernels::pack_recurrent_bf16(w.w_hh, H, ws.bf16_recurrent_t[l].data());
}

// One layer's forward pass: in bfloat16 where the workspace says so, else float32 (or double).
template <typename T>
void layer_forward(const ModelLayout& L, const LstmWeights<const T>& w, int l, const T* in, int steps, int batch,
                   ModelWorkspace<T>& ws, RecurrentState<T>* state) {
  if constexpr (std::is_same_v<T, float>) {
    if (ws.bf16) {  // the float32 panels stay unpacked (and unallocated): the backward loop reads bf16 ones
      pack_bf16_for_pass(L, w, l, ws);
      return lstm_forward_bf16(L.lstm[l], w, in, steps, batch, initial_h(state, l), initial_c(state, l), ws.layers[l],
                               ws.bf16_recurrent[l].data(), ws.bf16_input[l].data(), ws.bf16_pairs);
    }
  }
  lstm_forward(L.lstm[l], w, in, steps, batch, initial_h(state, l), initial_c(state, l), ws.layers[l],
               pack_recurrent_for_pass(L, w, l, ws));
}

// Layer l's W_hh for the bfloat16 backward loop, or null for a float32 pass.
template <typename T>
const std::uint16_t* bf16_panel(const ModelWorkspace<T>& ws, int l) {
  return ws.bf16 && std::is_same_v<T, float> ? ws.bf16_recurrent_t[l].data() : nullptr;
}

// The forward pass on parameters that may change between calls. Returns
// whether it applied `dropout` (masks given, and checked to fit).
template <typename T>
bool forward(const ModelLayout& L, const T* params, const T* x, int steps, int batch, ModelWorkspace<T>& ws,
             RecurrentState<T>* state, const LayerDropout<T>* dropout) {
  const int layers = static_cast<int>(L.lstm.size());
  ws.layers.resize(layers);
  ws.scratch.resize(layers);
  ws.recurrent_panels.resize(layers);
  const bool dropped = dropping(L, dropout, steps, batch);
  if (dropped) ws.dropped.resize(layers - 1);
  for (int l = 0; l < layers; ++l) {
    if (dropped && l > 0) {
      ws.dropped[l - 1].resize(dropout->masks[l - 1].size());
      mask_values(ws.layers[l - 1].outputs(), dropout->masks[l - 1], ws.dropped[l - 1].data());
    }
    const LstmWeights<const T> w = L.lstm[l].weights(params + L.lstm_offset(l));
    layer_forward(L, w, l, layer_input(x, l, ws, dropped), steps, batch, ws, state);
  }
  ws.z.resize(static_cast<std::size_t>(steps) * batch * L.head.outputs());
  head_project(L.head, head_weights(L.head, params + L.head_offset()), ws.layers[layers - 1].outputs(), steps * batch,
               ws.z.data(), ws.bf16);
  keep_final_state(L, batch, ws, state);
  return dropped;
}

// One generation step of the whole stack and the head in one OpenMP region
// (one thread start a frame), every product read from the packed panels.
void single_step_in_one_region(const PackedModel& P, const float* x, int batch, ModelWorkspace<float>& ws,
                               const RecurrentState<float>* state) {
  const ModelLayout& L = P.layout();
  const int layers = static_cast<int>(L.lstm.size()), H = L.config.hidden;
  ws.step_plan.resize(layers);
  for (int l = 0; l < layers; ++l) {
    lstm_begin(1, batch, H, initial_h(state, l), initial_c(state, l), ws.layers[l]);
    ws.step_plan[l] = {&P.lstm(l), P.recurrent(l), P.input(l), L.lstm[l].input, H, &ws.layers[l],
                       l == 0 ? x : ws.layers[l - 1].outputs()};
  }
  const kernels::LinearProduct head_product{P.head().weight, P.head().bias, L.head.outputs(), H, batch,
                                            ws.layers[layers - 1].outputs(), ws.z.data()};
  kernels::forward_layers(ws.step_plan.data(), layers, &head_product);
}

// The targets [rows, c]: the first c values of each frame of x[1..T] (frames
// w wide), minus those of the frame read with a delta target. x[1..T] itself
// where that is all it holds (an absolute target, no condition), else
// gathered into ws.target.
template <typename T>
const T* targets(const ModelLayout& L, const T* x, const T* read, int rows, int batch, ModelWorkspace<T>& ws) {
  const std::size_t c = L.config.input, w = L.config.read_width();
  const T* next = x + static_cast<std::size_t>(batch) * w;  // x[1..T]
  if (w == c && !L.config.delta) return next;
  ws.target.resize(static_cast<std::size_t>(rows) * c);
  for (std::size_t r = 0; r < static_cast<std::size_t>(rows); ++r)
    for (std::size_t d = 0; d < c; ++d) {
      const std::size_t i = r * w + d;
      // N(x_{t+1} | x_t + mu, sigma) = N(x_{t+1} - x_t | mu, sigma): the same loss on the motion.
      ws.target[r * c + d] = L.config.delta ? next[i] - read[i] : next[i];
    }
  return ws.target.data();
}

// The loss of x[1..T] from the head's outputs in ws.z, and with grads its
// gradient in ws.dz; `read` is what the network read (a delta target is the
// motion from it).
template <typename T>
double head_loss(const ModelLayout& L, const T* x, const T* read, int steps, int batch, ModelWorkspace<T>& ws,
                 bool grads) {
  const int rows = steps * batch;
  const T* target = targets(L, x, read, rows, batch, ws);
  const double scale = 1.0 / rows;
  if (grads) ws.dz.resize(ws.z.size());
  T* dz = grads ? ws.dz.data() : nullptr;
  return (L.head.kind == HeadKind::Mdn ? mdn_nll(L.head, ws.z.data(), target, rows, dz, scale)
                                       : mse_loss(L.head, ws.z.data(), target, rows, dz, scale)) *
         scale;
}

}  // namespace

bool bf16_training_available(const ModelConfig& config) { return bf16_training_refusal(config).empty(); }

std::string bf16_training_refusal(const ModelConfig& config) {
  if (config.hidden % 16 != 0)
    return "--bf16: the bfloat16 kernels need --hidden a multiple of 16, not " + std::to_string(config.hidden);
  if (!kernels::bf16_available())
    return "--bf16: this CPU has no AVX512_BF16 (or chor's AVX-512 kernels are off): train without --bf16, in float32";
  return "";
}

template <typename T>
void model_forward(const ModelLayout& L, const T* params, const T* x, int steps, int batch, ModelWorkspace<T>& ws,
                   RecurrentState<T>* state) {
  forward<T>(L, params, x, steps, batch, ws, state, nullptr);
}

void model_forward(const PackedModel& P, const float* x, int steps, int batch, ModelWorkspace<float>& ws,
                   RecurrentState<float>* state) {
  const ModelLayout& L = P.layout();
  const int layers = static_cast<int>(L.lstm.size());
  ws.layers.resize(layers);
  ws.z.resize(static_cast<std::size_t>(steps) * batch * L.head.outputs());
  if (steps == 1 && P.on_kernels() && P.precision() == Precision::Float32) {
    single_step_in_one_region(P, x, batch, ws, state);
    return keep_final_state(L, batch, ws, state);
  }
  for (int l = 0; l < layers; ++l) {
    const float* in = l == 0 ? x : ws.layers[l - 1].outputs();
    if (P.precision() == Precision::BFloat16)
      lstm_forward_bf16(L.lstm[l], P.lstm(l), in, steps, batch, initial_h(state, l), initial_c(state, l),
                        ws.layers[l], P.recurrent_bf16(l), P.input_bf16(l), ws.bf16_pairs);
    else  // windows project all their inputs in one GEMM
      lstm_forward(L.lstm[l], P.lstm(l), in, steps, batch, initial_h(state, l), initial_c(state, l), ws.layers[l],
                   P.recurrent(l));
  }
  head_project(L.head, P.head(), ws.layers[layers - 1].outputs(), steps * batch, ws.z.data());
  keep_final_state(L, batch, ws, state);
}

double model_loss(const PackedModel& P, const float* x, int steps, int batch, ModelWorkspace<float>& ws,
                  RecurrentState<float>* state) {
  model_forward(P, x, steps, batch, ws, state);
  return head_loss(P.layout(), x, x, steps, batch, ws, false);
}

template <typename T>
double model_loss(const ModelLayout& L, const T* params, const T* x, int steps, int batch, ModelWorkspace<T>& ws,
                  T* grads, RecurrentState<T>* state, const T* input, const LayerDropout<T>* dropout,
                  const GradientsReady& gradients_ready, T* dread) {
  const int layers = static_cast<int>(L.lstm.size()), H = L.config.hidden, rows = steps * batch;
  const T* read = input ? input : x;  // what the network reads: x[0..T-1] or its noisy copy
  const bool dropped = forward(L, params, read, steps, batch, ws, state, dropout);
  const double nll = head_loss(L, x, read, steps, batch, ws, grads != nullptr);
  if (!grads) return nll;
  // backward: head, then the stack from the top
  HeadWeights<T> head_grads = head_weights(L.head, grads + L.head_offset());
  ws.dtop.resize(static_cast<std::size_t>(rows) * H);
  head_project_backward(L.head, head_weights(L.head, params + L.head_offset()), ws.layers[layers - 1].outputs(),
                        ws.dz.data(), rows, head_grads, ws.dtop.data(), ws.bf16);
  if (gradients_ready) gradients_ready(L.head_offset());
  for (int l = layers - 1; l >= 0; --l) {
    LstmWeights<T> g = L.lstm[l].weights(grads + L.lstm_offset(l));
    T* dx = l == 0 ? dread : nullptr;
    if (l > 0) {
      ws.dlayer.resize(static_cast<std::size_t>(rows) * H);
      dx = ws.dlayer.data();
    }
    // One scratch for every layer: the backward pass visits them one at a time.
    const std::vector<T>& panel = ws.recurrent_panels[l];
    lstm_backward<T>(L.lstm[l], L.lstm[l].weights(params + L.lstm_offset(l)), layer_input(read, l, ws, dropped),
                     ws.layers[l], ws.dtop.data(), nullptr, nullptr, g, dx, nullptr, nullptr, ws.scratch[0],
                     panel.empty() ? nullptr : panel.data(), bf16_panel(ws, l));
    if (gradients_ready) gradients_ready(L.lstm_offset(l));
    if (l == 0) continue;
    // dx is the gradient of what layer l read: through the mask to the outputs of the layer below.
    if (dropped) mask_values(dx, dropout->masks[l - 1], dx);
    std::swap(ws.dtop, ws.dlayer);
  }
  return nll;
}

template <typename T>
const std::vector<T>& point_predictions(const ModelLayout& L, const T* x, int steps, int batch, ModelWorkspace<T>& ws) {
  const std::size_t rows = static_cast<std::size_t>(steps) * batch, c = L.config.input, w = L.config.read_width();
  ws.prediction.resize(rows * c);
  point_prediction(L.head, ws.z.data(), steps * batch, ws.prediction.data());
  if (L.config.delta)  // offsets from the own values of the frame read
    for (std::size_t r = 0; r < rows; ++r)
      for (std::size_t d = 0; d < c; ++d) ws.prediction[r * c + d] += x[r * w + d];
  return ws.prediction;
}

template void model_forward<float>(const ModelLayout&, const float*, const float*, int, int, ModelWorkspace<float>&,
                                   RecurrentState<float>*);
template void model_forward<double>(const ModelLayout&, const double*, const double*, int, int,
                                    ModelWorkspace<double>&, RecurrentState<double>*);
template const std::vector<float>& point_predictions<float>(const ModelLayout&, const float*, int, int,
                                                            ModelWorkspace<float>&);
template const std::vector<double>& point_predictions<double>(const ModelLayout&, const double*, int, int,
                                                              ModelWorkspace<double>&);
template void init_parameters<float>(const ModelLayout&, std::uint64_t, std::vector<float>&);
template void init_parameters<double>(const ModelLayout&, std::uint64_t, std::vector<double>&);
template double model_loss<float>(const ModelLayout&, const float*, const float*, int, int, ModelWorkspace<float>&,
                                  float*, RecurrentState<float>*, const float*, const LayerDropout<float>*,
                                  const GradientsReady&, float*);
template double model_loss<double>(const ModelLayout&, const double*, const double*, int, int,
                                   ModelWorkspace<double>&, double*, RecurrentState<double>*, const double*,
                                   const LayerDropout<double>*, const GradientsReady&, double*);

}  // namespace chor::nn
