#include "train/trainer.hpp"

#include <charconv>
#include <chrono>
#include <cmath>
#include <fstream>
#include <random>
#include <limits>
#include <sstream>

#include <fmt/format.h>

#include "common/atomic_file.hpp"
#include "common/errors.hpp"
#include "common/fnv1a.hpp"
#include "common/json_field.hpp"
#include "common/safetensors.hpp"
#include "motion/clip_store.hpp"
#include "motion/pose.hpp"
#include "nn/packed_model.hpp"
#include "train/dropout.hpp"
#include "train/gradient_reducer.hpp"
#include "train/windows.hpp"

namespace chor::train {

namespace fs = std::filesystem;
using nlohmann::json;

// ---------------------------------------------------------------- configuration

void TrainConfig::validate() const {
  model.validate();
  optimizer.validate();
  auto need = [](bool ok, const char* field, const std::string& what) {
    if (!ok) throw ParameterError(fmt::format("{}: {}", field, what));
  };
  need(seq >= 1 && seq <= 100000, "--seq", "must be between 1 and 100000 frames");
  need(batch >= 1 && batch <= 100000, "--batch", "must be between 1 and 100000 windows");
  need(steps >= 1, "--steps", "must be at least 1");
  need(val_every >= 1, "--val-every", "must be at least 1");
  need(checkpoint_every >= 1, "--checkpoint-every", "must be at least 1");
  need(log_every >= 1, "--log-every", "must be at least 1");
  need(val_windows >= 1, "--val-windows", "must be at least 1");
  need(input_noise >= 0 && input_noise <= 10, "--input-noise", "must be between 0 and 10 (normalized units)");
  need(auto_condition >= 0 && auto_condition <= 1000, "--auto-condition", "must be between 0 and 1000 frames");
  need(!(auto_condition > 0 && tbptt), "--auto-condition", "does not combine with --tbptt");
  need(dropout >= 0 && dropout < 1, "--dropout", "must be a probability at least 0 and below 1");
  need(dropout == 0 || model.layers > 1, "--dropout", "acts between LSTM layers: needs --layers 2 or more");
  augment.validate();
}

// Every setting but the augmentation's.
static json settings_json(const TrainConfig& c) {
  const nn::ModelConfig& m = c.model;
  const OptimizerConfig& o = c.optimizer;
  return {{"model",
           {{"input", m.input}, {"hidden", m.hidden}, {"layers", m.layers}, {"mixtures", m.mixtures},
            {"diagonal_sigma", m.diagonal_sigma}, {"sigma_min", m.sigma_min}, {"cell", "peephole"},
            {"target", m.delta ? "delta" : "absolute"}, {"loss", m.head == nn::HeadKind::Mdn ? "mdn" : "mse"}}},
          {"optimizer",
           {{"kind", to_string(o.kind)}, {"lr", o.lr}, {"rms_decay", o.rms_decay}, {"beta1", o.beta1},
            {"beta2", o.beta2}, {"eps", o.eps}, {"weight_decay", o.weight_decay}, {"clip_norm", o.clip_norm}}},
          {"seq", c.seq}, {"batch", c.batch}, {"steps", c.steps}, {"val_every", c.val_every},
          {"checkpoint_every", c.checkpoint_every}, {"log_every", c.log_every}, {"val_windows", c.val_windows},
          {"seed", c.seed}, {"tbptt", c.tbptt}, {"input_noise", c.input_noise}, {"auto_condition", c.auto_condition},
          {"dropout", c.dropout}, {"init", c.init.empty() ? json(nullptr) : json(c.init)},
          {"coordinates", to_string(c.coords)}};
}

json to_json(const TrainConfig& c) {
  json out = settings_json(c);
  // Only an augmented run says so: other runs' config.json stay as they were.
  if (c.augment.any()) out["augment"] = augment_to_json(c.augment);
  return out;
}

TrainConfig train_config_from_json(const json& j, const std::string& file) {
  TrainConfig c;
  const json m = json_field<json>(j, "model", file), o = json_field<json>(j, "optimizer", file);
  c.model = {json_field<int>(m, "input", file), json_field<int>(m, "hidden", file), json_field<int>(m, "layers", file),
             json_field<int>(m, "mixtures", file), json_field<bool>(m, "diagonal_sigma", file),
             json_field<double>(m, "sigma_min", file)};
  const std::string target = m.value("target", "absolute");
  if (target != "absolute" && target != "delta") throw InputError(file, 0, "target", "must be absolute or delta");
  c.model.delta = target == "delta";
  const std::string loss = m.value("loss", "mdn");
  if (loss != "mdn" && loss != "mse") throw InputError(file, 0, "loss", "must be mdn or mse");
  c.model.head = loss == "mdn" ? nn::HeadKind::Mdn : nn::HeadKind::Mse;
  c.optimizer.kind = parse_optimizer(json_field<std::string>(o, "kind", file));
  c.optimizer.lr = json_field<double>(o, "lr", file);
  c.optimizer.rms_decay = json_field<double>(o, "rms_decay", file);
  c.optimizer.beta1 = json_field<double>(o, "beta1", file);
  c.optimizer.beta2 = json_field<double>(o, "beta2", file);
  c.optimizer.eps = json_field<double>(o, "eps", file);
  c.optimizer.weight_decay = json_field<double>(o, "weight_decay", file);
  c.optimizer.clip_norm = json_field<double>(o, "clip_norm", file);
  c.seq = json_field<int>(j, "seq", file);
  c.batch = json_field<int>(j, "batch", file);
  c.steps = json_field<long>(j, "steps", file);
  c.val_every = json_field<int>(j, "val_every", file);
  c.checkpoint_every = json_field<int>(j, "checkpoint_every", file);
  c.log_every = json_field<int>(j, "log_every", file);
  c.val_windows = json_field<int>(j, "val_windows", file);
  c.seed = json_field<std::uint64_t>(j, "seed", file);
  c.tbptt = j.value("tbptt", false);
  c.input_noise = j.value("input_noise", 0.0);
  c.auto_condition = j.value("auto_condition", 0);
  c.dropout = j.value("dropout", 0.0);
  if (j.contains("init") && j["init"].is_string()) c.init = j["init"].get<std::string>();
  const std::string coords = j.value("coordinates", "world");
  const auto parsed = parse_coordinates(coords);
  if (!parsed) throw InputError(file, 0, "train.coordinates", fmt::format("'{}' is not {}", coords, kCoordinateNames));
  c.coords = *parsed;
  if (j.contains("augment")) c.augment = augment_from_json(j["augment"], file);
  return c;
}

namespace {

// ---------------------------------------------------------------- files of a run

SafeTensorsFile params_file(const nn::ModelLayout& layout, const std::vector<float>& params, long step) {
  SafeTensorsFile f;
  for (const nn::TensorInfo& t : layout.tensors) f.tensors.push_back(make_f32(t.name, t.shape, params.data() + t.offset));
  f.metadata["format"] = "chor.model";
  f.metadata["step"] = std::to_string(step);
  return f;
}

std::vector<float> params_from_file(const nn::ModelLayout& layout, const SafeTensorsFile& f, const std::string& file) {
  std::vector<float> params(layout.parameters);
  for (const nn::TensorInfo& t : layout.tensors) {
    const SafeTensor* st = f.find(t.name);
    if (!st) throw InputError(file, 0, t.name, "tensor missing");
    if (st->shape != t.shape) throw InputError(file, 0, t.name, "shape differs from config.json's model");
    const std::vector<float> v = as_f32(*st, file);
    std::copy(v.begin(), v.end(), params.begin() + static_cast<std::ptrdiff_t>(t.offset));
  }
  for (float p : params)
    if (!std::isfinite(p)) throw InputError(file, 0, "", "parameters contain NaN or infinity");
  return params;
}

struct RunState {
  long step = 0;
  std::string rng;
  std::vector<WindowRef> lanes;  // truncated BPTT
  double best_val = std::numeric_limits<double>::infinity();
  long best_step = 0;
};

json to_json(const RunState& s) {
  json lanes = json::array();
  for (const WindowRef& l : s.lanes) lanes.push_back({l.clip, l.start});
  return {{"step", s.step}, {"rng", s.rng}, {"best_val_nll", std::isfinite(s.best_val) ? json(s.best_val) : json(nullptr)},
          {"best_step", s.best_step}, {"lanes", lanes}};
}

RunState run_state_from_json(const json& j, const std::string& file) {
  RunState s;
  s.step = json_field<long>(j, "step", file);
  s.rng = json_field<std::string>(j, "rng", file);
  if (!j.at("best_val_nll").is_null()) s.best_val = json_field<double>(j, "best_val_nll", file);
  s.best_step = json_field<long>(j, "best_step", file);
  for (const auto& l : j.value("lanes", json::array())) {
    const auto v = l.get<std::vector<std::size_t>>();
    if (v.size() != 2) throw InputError(file, 0, "lanes", "each lane is [clip, start]");
    s.lanes.push_back({v[0], v[1]});
  }
  return s;
}

SafeTensorsFile recurrent_file(const nn::RecurrentState<float>& carried) {
  SafeTensorsFile f;
  for (std::size_t l = 0; l < carried.h.size(); ++l) {
    f.tensors.push_back(make_f32(fmt::format("h.{}", l), {carried.h[l].size()}, carried.h[l].data()));
    f.tensors.push_back(make_f32(fmt::format("c.{}", l), {carried.c[l].size()}, carried.c[l].data()));
  }
  return f;
}

nn::RecurrentState<float> recurrent_from_file(const fs::path& file, int layers, std::size_t size) {
  nn::RecurrentState<float> carried;
  if (!fs::exists(file)) return carried;
  const SafeTensorsFile f = load_safetensors(file);
  for (int l = 0; l < layers; ++l) {
    const SafeTensor* h = f.find(fmt::format("h.{}", l));
    const SafeTensor* c = f.find(fmt::format("c.{}", l));
    if (!h || !c) throw InputError(file.string(), 0, fmt::format("h.{}", l), "tensor missing");
    carried.h.push_back(as_f32(*h, file.string()));
    carried.c.push_back(as_f32(*c, file.string()));
    if (carried.h.back().size() != size || carried.c.back().size() != size)
      throw InputError(file.string(), 0, fmt::format("h.{}", l), fmt::format("must hold batch x hidden = {} values", size));
  }
  return carried;
}

void save_latest(const fs::path& run, const nn::ModelLayout& layout, const std::vector<float>& params,
                 const OptimizerState& opt, const RunState& state, const nn::RecurrentState<float>& carried) {
  build_directory_atomic(run / "checkpoints" / "latest", true, [&](const fs::path& dir) {
    if (!carried.h.empty()) save_safetensors(dir / "recurrent.safetensors", recurrent_file(carried));
    save_safetensors(dir / "model.safetensors", params_file(layout, params, state.step));
    SafeTensorsFile o;  // RMSProp keeps only the second moment; Adam both
    if (!opt.second.empty()) o.tensors.push_back(make_f32("second_moment", {opt.second.size()}, opt.second.data()));
    if (!opt.first.empty()) o.tensors.push_back(make_f32("first_moment", {opt.first.size()}, opt.first.data()));
    o.metadata["optimizer_step"] = std::to_string(opt.step);
    save_safetensors(dir / "optimizer.safetensors", o);
    write_file_atomic(dir / "state.json", to_json(state).dump(1) + "\n");
  });
}

void save_best(const fs::path& run, const nn::ModelLayout& layout, const std::vector<float>& params, long step,
               double val) {
  build_directory_atomic(run / "checkpoints" / "best", true, [&](const fs::path& dir) {
    save_safetensors(dir / "model.safetensors", params_file(layout, params, step));
    write_file_atomic(dir / "state.json", json{{"step", step}, {"val_nll", val}}.dump(1) + "\n");
  });
}

std::uint64_t parse_count(const std::string& text, const std::string& file, const char* field) {
  std::uint64_t v = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc() || end != text.data() + text.size())
    throw InputError(file, 0, field, fmt::format("'{}' is not a whole number", text));
  return v;
}

OptimizerState load_optimizer(const fs::path& file, std::size_t n) {
  const SafeTensorsFile f = load_safetensors(file);
  OptimizerState s;
  for (const char* name : {"first_moment", "second_moment"}) {
    const SafeTensor* t = f.find(name);
    if (!t) continue;
    std::vector<float> v = as_f32(*t, file.string());
    if (v.size() != n) throw InputError(file.string(), 0, name, "size differs from the model's");
    (std::string(name) == "first_moment" ? s.first : s.second) = std::move(v);
  }
  const auto it = f.metadata.find("optimizer_step");
  if (it == f.metadata.end()) throw InputError(file.string(), 0, "optimizer_step", "missing from the metadata");
  s.step = parse_count(it->second, file.string(), "optimizer_step");
  return s;
}

// The joints the recorded training dance keeps straight (pose.hpp), by name:
// generation's rigid body keeps them straight whatever a short prime does.
json stiff_joint_names(const Corpus& recorded) {
  std::vector<const Clip*> clips;
  for (const CorpusClip& c : recorded.clips)
    if (c.split == Split::Train) clips.push_back(&c.clip);
  const std::vector<bool> stiff = stiff_joints(clips);
  json names = json::array();
  for (std::size_t j = 0; j < stiff.size(); ++j)
    if (stiff[j]) names.push_back(recorded.skeleton.names[j]);
  return names;
}

json run_config(const Corpus& corpus, const Corpus& recorded, const Normalization& normalization,
                const std::string& corpus_path, const TrainConfig& config) {
  json skeleton = skeleton_to_json(corpus.skeleton);
  skeleton["name"] = corpus.skeleton_name;
  return {{"format", "chor.run"},
          {"version", 1},
          {"corpus", corpus_path},
          {"fps", corpus.fps},
          {"skeleton", skeleton},
          {"normalization", {{"mean", normalization.mean}, {"std", normalization.std}}},
          {"stiff_joints", stiff_joint_names(recorded)},
          {"train", to_json(config)}};
}

// A lane that starts a new clip starts from the zero state.
void reset_lanes(nn::RecurrentState<float>& carried, const std::vector<bool>& restarted, int hidden) {
  for (std::size_t l = 0; l < carried.h.size(); ++l)
    for (std::size_t b = 0; b < restarted.size(); ++b)
      if (restarted[b]) {
        std::fill_n(carried.h[l].begin() + static_cast<std::ptrdiff_t>(b * hidden), hidden, 0.f);
        std::fill_n(carried.c[l].begin() + static_cast<std::ptrdiff_t>(b * hidden), hidden, 0.f);
      }
}

// Keeps the log lines up to `step`: after a resume the log continues exactly from the checkpoint.
void truncate_log(const fs::path& log, long step) {
  if (!fs::exists(log)) return;
  std::ifstream in(log);
  std::string line, kept;
  while (std::getline(in, line)) {
    try {
      if (json::parse(line).value("step", 0L) <= step) kept += line + "\n";
    } catch (const json::exception&) {  // a line cut by a crash
    }
  }
  write_file_atomic(log, kept);
}

}  // namespace

// ---------------------------------------------------------------- denoising input

namespace {

// The noisy copy of a batch's first T frames [T, B, c] that denoising training
// reads: per window and value one offset ~ N(0, s^2), per frame jitter
// ~ N(0, (s/2)^2). Drawn from (seed, step) alone, so a resumed run draws the
// same noise without keeping any state.
void add_input_noise(const std::vector<float>& batch, const TrainConfig& config, long step, Shard shard,
                     std::vector<float>& noisy) {
  const std::size_t B = config.batch, c = config.model.input, frame = B * c;
  std::seed_seq seq{static_cast<std::uint32_t>(config.seed), static_cast<std::uint32_t>(config.seed >> 32),
                    static_cast<std::uint32_t>(step), static_cast<std::uint32_t>(step >> 32), 0x6e6f6973u};
  std::mt19937_64 rng(seq);
  std::normal_distribution<float> offset(0.f, static_cast<float>(config.input_noise)),
      jitter(0.f, static_cast<float>(config.input_noise / 2));
  std::vector<float> offsets(frame);
  for (float& o : offsets) o = offset(rng);
  // The whole batch's noise is drawn, in order, and the shard's lanes keep theirs.
  const std::size_t first = static_cast<std::size_t>(shard.first), count = static_cast<std::size_t>(shard.count);
  noisy.resize(static_cast<std::size_t>(config.seq) * count * c);
  for (std::size_t t = 0, i = 0; t < static_cast<std::size_t>(config.seq); ++t)
    for (std::size_t b = 0; b < B; ++b)
      for (std::size_t d = 0; d < c; ++d, ++i) {
        const float j = jitter(rng);
        if (b < first || b >= first + count) continue;
        const std::size_t local = (t * count + b - first) * c + d;
        noisy[local] = batch[local] + offsets[i % frame] + j;
      }
}

// ---------------------------------------------------------------- validation

// Fixed windows of one split (the held-out clips for validation), normalized
// once per run rather than at every validation.
struct WindowSet {
  Sequences seqs;
  std::vector<WindowRef> refs;
  int seq = 0;
};

WindowSet window_set(Sequences seqs, int seq, int max_windows) {
  WindowSet v{std::move(seqs), {}, seq};
  v.refs = fixed_windows(v.seqs, seq + 1, static_cast<std::size_t>(max_windows));
  return v;
}

WindowSet validation_set(const ModelFrames& frames, int seq, int max_windows) {
  return window_set(normalized_sequences(frames, Split::Validation), seq, max_windows);
}

// Each rank of a job measures its share of the windows; the sums are the job's.
ValidationMetrics metrics_on(const nn::ModelLayout& layout, const std::vector<float>& params, const WindowSet& v,
                             int batch, bool bf16 = false, Collective& comm = single_process()) {
  ValidationMetrics m;
  m.windows = v.refs.size();
  if (v.refs.empty()) return m;
  // Packed once for all the call's batches.
  const nn::PackedModel packed(layout, params.data(), bf16 ? nn::Precision::BFloat16 : nn::Precision::Float32);
  nn::ModelWorkspace<float> ws;
  std::vector<float> x;
  const std::size_t dims = static_cast<std::size_t>(v.seqs.dims);
  const Shard mine = shard_of(static_cast<int>(v.refs.size()), comm.rank(), comm.size());
  const std::size_t end = static_cast<std::size_t>(mine.first + mine.count);
  double sums[3] = {0, 0, 0};  // NLL of the windows, squared errors, values
  for (std::size_t first = static_cast<std::size_t>(mine.first); first < end; first += static_cast<std::size_t>(batch)) {
    const std::size_t count = std::min(end - first, static_cast<std::size_t>(batch));
    gather_windows(v.seqs, v.refs, first, count, v.seq + 1, x);
    sums[0] += nn::model_loss(packed, x.data(), v.seq, static_cast<int>(count), ws) * static_cast<double>(count);
    const std::vector<float>& pred = nn::point_predictions(layout, x.data(), v.seq, static_cast<int>(count), ws);
    // Row t predicts x[t+1]; from t = 1 on, so that constant velocity has x[t-1].
    for (std::size_t i = count * dims; i < pred.size(); ++i, ++sums[2]) {
      const double d = pred[i] - x[i + count * dims];
      sums[1] += d * d;
    }
  }
  comm.sum(sums, 3);
  if (layout.head.kind == nn::HeadKind::Mdn) m.nll = sums[0] / static_cast<double>(v.refs.size());
  m.mse = sums[2] > 0 ? sums[1] / sums[2] : m.mse;
  return m;
}

double constant_velocity_on(const WindowSet& v) {
  const std::size_t dims = static_cast<std::size_t>(v.seqs.dims);
  double sq = 0, values = 0;
  for (const WindowRef& r : v.refs) {
    const float* f = v.seqs.frames[r.clip].data() + r.start * dims;
    for (int t = 1; t < v.seq; ++t)
      for (std::size_t k = 0; k < dims; ++k, ++values) {
        const double d = 2.0 * f[t * dims + k] - f[(t - 1) * dims + k] - f[(t + 1) * dims + k];
        sq += d * d;
      }
  }
  return values > 0 ? sq / values : std::numeric_limits<double>::quiet_NaN();
}

// Per-dimension variance of the frame-to-frame motion of the training clips.
double motion_variance(const Sequences& train) {
  const std::size_t dims = static_cast<std::size_t>(train.dims);
  double sq = 0, n = 0;
  for (const auto& f : train.frames)
    for (std::size_t i = dims; i < f.size(); ++i, ++n) sq += (f[i] - f[i - dims]) * static_cast<double>(f[i] - f[i - dims]);
  return sq / n;
}

double previous_frame_on(double var, const WindowSet& v) {
  if (v.refs.empty()) return std::numeric_limits<double>::quiet_NaN();
  const std::size_t dims = static_cast<std::size_t>(v.seqs.dims);
  double total = 0, frames = 0;
  for (const WindowRef& r : v.refs) {
    const float* f = v.seqs.frames[r.clip].data() + r.start * dims;
    for (int t = 1; t <= v.seq; ++t, ++frames) {
      double d2 = 0;
      for (std::size_t k = 0; k < dims; ++k) d2 += std::pow(f[t * dims + k] - f[(t - 1) * dims + k], 2);
      total += 0.5 * static_cast<double>(dims) * std::log(2 * M_PI * var) + d2 / (2 * var);
    }
  }
  return total / frames;
}

RunMetrics baselines_on(const Sequences& train, const WindowSet& v) {
  RunMetrics m;
  m.constant_velocity_mse = constant_velocity_on(v);
  m.previous_frame_nll = previous_frame_on(motion_variance(train), v);
  return m;
}

}  // namespace

ValidationMetrics validation_metrics(const nn::ModelLayout& layout, const std::vector<float>& params,
                                     const ModelFrames& frames, int seq, int max_windows, int batch, bool bf16) {
  return metrics_on(layout, params, validation_set(frames, seq, max_windows), batch, bf16);
}

double validation_nll(const nn::ModelLayout& layout, const std::vector<float>& params, const ModelFrames& frames,
                      int seq, int max_windows, int batch, bool bf16) {
  return validation_metrics(layout, params, frames, seq, max_windows, batch, bf16).nll;
}

double constant_velocity_mse(const ModelFrames& frames, int seq, int max_windows) {
  return constant_velocity_on(validation_set(frames, seq, max_windows));
}

double previous_frame_gaussian_nll(const ModelFrames& frames, int seq, int max_windows) {
  return previous_frame_on(motion_variance(normalized_sequences(frames, Split::Train)),
                           validation_set(frames, seq, max_windows));
}

// ---------------------------------------------------------------- training

RunMetrics baseline_metrics(const ModelFrames& frames, int seq, int max_windows) {
  return baselines_on(normalized_sequences(frames, Split::Train), validation_set(frames, seq, max_windows));
}

json to_json(const RunMetrics& m) {
  auto num = [](double v) { return std::isfinite(v) ? json(v) : json(nullptr); };
  return {{"step", m.step},
          {"validation_windows", m.model.windows},
          {"model", {{"val_nll", num(m.model.nll)}, {"val_mse", num(m.model.mse)},
                     {"train_nll", num(m.model_on_training.nll)}, {"train_mse", num(m.model_on_training.mse)}}},
          {"training_windows", m.model_on_training.windows},
          {"constant_velocity", {{"val_nll", nullptr}, {"val_mse", num(m.constant_velocity_mse)}}},
          {"previous_frame_gaussian", {{"val_nll", num(m.previous_frame_nll)}, {"val_mse", nullptr}}}};
}

namespace {

// The weights a fresh run starts from: config.init's best, or new ones.
std::vector<float> initial_parameters(const nn::ModelLayout& layout, const TrainConfig& config,
                                      const Normalization& normalization) {
  std::vector<float> params;
  if (config.init.empty()) {
    nn::init_parameters(layout, config.seed, params);
    return params;
  }
  const LoadedModel from = load_model(config.init, "best");
  const std::string coords = from.config.at("train").value("coordinates", "world");
  if (coords != to_string(config.coords))
    throw ParameterError(fmt::format("--init {}: it reads {} coordinates, this run {}", config.init, coords,
                                     to_string(config.coords)));
  const json ours = to_json(config).at("model"), theirs = from.config.at("train").at("model");
  if (ours != theirs)
    throw ParameterError(fmt::format("--init {}: its model {} is not this run's {}", config.init, theirs.dump(), ours.dump()));
  const json& norm = from.config.at("normalization");
  for (std::size_t i = 0; i < normalization.mean.size(); ++i)
    if (std::abs(norm.at("mean").at(i).get<double>() - normalization.mean[i]) > 1e-6 ||
        std::abs(norm.at("std").at(i).get<double>() - normalization.std[i]) > 1e-6)
      throw ParameterError(fmt::format("--init {}: it was trained with another normalization (value {}): "
                                       "fine-tune on the corpus it was trained on",
                                       config.init, i));
  return from.params;
}

// What a run starts from: fresh weights, or its latest checkpoint. Rank 0
// reads it (only it needs the run folder) and sends it to the others.
struct StartingPoint {
  std::vector<float> params;
  OptimizerState opt;
  RunState state;
  nn::RecurrentState<float> carried;  // truncated BPTT: every lane of the global batch
};

StartingPoint read_starting_point(const nn::ModelLayout& layout, const TrainConfig& config,
                                  const Normalization& normalization, const fs::path& run, bool resume) {
  StartingPoint p;
  const fs::path latest = run / "checkpoints" / "latest";
  if (!resume) {
    fs::create_directories(run / "checkpoints");
    p.params = initial_parameters(layout, config, normalization);
    return p;
  }
  if (!fs::exists(latest / "state.json"))
    throw InputError(run.string(), 0, "", "has no checkpoint to resume from (checkpoints/latest/state.json)");
  p.state = run_state_from_json(read_json_file(latest / "state.json"), (latest / "state.json").string());
  p.params = params_from_file(layout, load_safetensors(latest / "model.safetensors"),
                              (latest / "model.safetensors").string());
  p.opt = load_optimizer(latest / "optimizer.safetensors", p.params.size());
  p.carried = recurrent_from_file(latest / "recurrent.safetensors", config.model.layers,
                                  static_cast<std::size_t>(config.batch) * config.model.hidden);
  truncate_log(run / "log.jsonl", p.state.step);
  return p;
}

void broadcast_starting_point(Collective& comm, StartingPoint& p) {
  if (comm.size() == 1) return;
  broadcast_floats(comm, p.params);
  std::string state = comm.rank() == 0 ? to_json(p.state).dump() : std::string();
  broadcast_string(comm, state);
  if (comm.rank() != 0) p.state = run_state_from_json(json::parse(state), "rank 0's checkpoint state");
  broadcast_floats(comm, p.opt.first);
  broadcast_floats(comm, p.opt.second);
  p.opt.step = static_cast<long>(broadcast_count(comm, static_cast<std::uint64_t>(p.opt.step)));
  const std::size_t layers = broadcast_count(comm, p.carried.h.size());
  p.carried.h.resize(layers);
  p.carried.c.resize(layers);
  for (std::size_t l = 0; l < layers; ++l) {
    broadcast_floats(comm, p.carried.h[l]);
    broadcast_floats(comm, p.carried.c[l]);
  }
}

// The shard's lanes of a recurrent state over the global batch ([B, H] a layer).
nn::RecurrentState<float> lanes_of(const nn::RecurrentState<float>& all, Shard shard, int hidden) {
  nn::RecurrentState<float> mine;
  const auto from = static_cast<std::ptrdiff_t>(shard.first) * hidden, n = static_cast<std::ptrdiff_t>(shard.count) * hidden;
  for (std::size_t l = 0; l < all.h.size(); ++l) {
    mine.h.emplace_back(all.h[l].begin() + from, all.h[l].begin() + from + n);
    mine.c.emplace_back(all.c[l].begin() + from, all.c[l].begin() + from + n);
  }
  return mine;
}

// Every lane's state on rank 0, in lane order (shards are contiguous in rank order).
nn::RecurrentState<float> gather_lanes(Collective& comm, const nn::RecurrentState<float>& mine) {
  if (comm.size() == 1) return mine;
  nn::RecurrentState<float> all;
  for (std::size_t l = 0; l < mine.h.size(); ++l) {
    all.h.push_back(comm.gather(mine.h[l]));
    all.c.push_back(comm.gather(mine.c[l]));
  }
  return all;
}

// Every rank must hold rank 0's weights and sampler after each step; checked at checkpoints.
void check_agreement(Collective& comm, long step, const std::vector<float>& params, const std::string& rng) {
  const auto mine = [&] {
    return fnv1a(rng.data(), rng.size(), fnv1a(params.data(), params.size() * sizeof(float)));
  };
  require_rank0s(comm, mine, [&] {
    return TrainingError(fmt::format("step {}: {}'s weights or window sampler differ from rank 0's", step, comm.where()));
  });
}

// What the network reads in a training step: null for the windows
// themselves, else their auto-conditioned and/or noisy copy (in `conditioned`, `noisy`).
const float* network_input(const nn::ModelLayout& layout, const std::vector<float>& params,
                           const std::vector<float>& batch, const TrainConfig& config, long step, Shard shard,
                           nn::ModelWorkspace<float>& ws, std::vector<float>& conditioned, std::vector<float>& noisy) {
  const float* read = nullptr;
  if (config.auto_condition > 0) {
    auto_condition_input(layout, params, batch, config, ws, conditioned);
    read = conditioned.data();
  }
  if (config.input_noise > 0) {
    add_input_noise(read ? conditioned : batch, config, step, shard, noisy);
    read = noisy.data();
  }
  return read;
}

// After the backward pass of a job's rank: waits for the gradient sums and
// sums the rank's loss, weighted by its share, into the batch's. The wait in seconds.
double finish_exchange(Collective& comm, GradientReducer& reducer, double share, double& loss) {
  if (comm.size() == 1) return 0;
  const auto w0 = std::chrono::steady_clock::now();
  reducer.finish();
  loss *= share;
  comm.sum(&loss, 1);
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
}

json log_line(const StepReport& r, int dims, double lr, int ranks) {
  json line = {{"step", r.step},          {"loss", r.loss},       {"loss_per_dim", r.loss / dims},
               {"grad_norm", r.grad_norm}, {"frames_per_s", r.frames_per_s}, {"elapsed_s", r.elapsed_s},
               {"lr", lr}};
  if (r.val_nll) {
    line["val_nll"] = *r.val_nll;
    line["val_nll_per_dim"] = *r.val_nll / dims;
  }
  if (r.val_mse) line["val_mse"] = *r.val_mse;
  if (ranks > 1) {
    line["ranks"] = ranks;
    line["exchange_wait_s"] = r.exchange_wait_s;
  }
  return line;
}

// The corpus training reads: `recorded` with config.augment's copies of its
// training clips (motion/augment.hpp) in `storage`, or `recorded` itself.
// Every rank builds the same (a pure function of corpus, options and seed);
// a mirror map missing on one node fails there and PeerFailed elsewhere.
const Corpus& with_augmentation(const Corpus& recorded, const TrainConfig& config, Collective& comm, Corpus& storage) {
  if (!config.augment.any()) return recorded;
  on_every_rank(comm, [&] { storage = augment_corpus(recorded, config.augment, config.seed); });
  return storage;
}

}  // namespace

RunMetrics train(const Corpus& recorded, const std::string& corpus_path, const TrainConfig& given, const fs::path& run,
                 bool resume, const std::function<void(const StepReport&)>& report, const DataParallel& parallel) {
  Collective& comm = parallel.comm ? *parallel.comm : single_process();
  const bool lead = comm.rank() == 0;  // writes the run folder and reports
  TrainConfig config = given;
  Corpus augmented;  // positions, before any conversion: every coordinate system reads the copies
  const Corpus& imported = with_augmentation(recorded, config, comm, augmented);
  // World frames are the corpus itself: only other coordinates need a converted copy.
  const FrameCodec codec(config.coords, imported.skeleton, corpus_path);
  const ModelFrames frames = model_frames(imported, codec);
  const int dims = frames.dims;
  if (config.model.input != dims)
    throw ParameterError(fmt::format("the model reads {} values a frame, the corpus has {} in {} coordinates",
                                     config.model.input, dims, to_string(config.coords)));
  config.validate();
  if (config.batch < comm.size())
    throw ParameterError(fmt::format("--batch {}: fewer windows than the job's {} ranks (each rank takes a share of "
                                     "every batch)",
                                     config.batch, comm.size()));
  const Shard shard = shard_of(config.batch, comm.rank(), comm.size());
  const nn::ModelLayout layout = nn::make_layout(config.model);
  const Sequences train_seqs = normalized_sequences(frames, Split::Train);
  if (train_seqs.frames.empty()) throw ParameterError(fmt::format("{}: the corpus has no training clips", corpus_path));
  WindowSampler sampler(train_seqs, config.seq + 1, config.seed);
  const WindowSet val_set = validation_set(frames, config.seq, config.val_windows);

  StartingPoint start;
  on_every_rank(comm, [&] {
    if (!lead) return;
    start = read_starting_point(layout, config, frames.normalization, run, resume);
    // config.json says how to rebuild the model; rewritten on resume for the new step count.
    write_file_atomic(run / "config.json",
                      run_config(imported, recorded, frames.normalization, corpus_path, config).dump(1) + "\n");
  });
  broadcast_starting_point(comm, start);
  std::vector<float>& params = start.params;
  OptimizerState& opt = start.opt;
  RunState& state = start.state;
  if (resume) {
    sampler.set_rng_state(state.rng);
    sampler.set_lanes(state.lanes);
  }
  // Truncated BPTT: the state each of this rank's lanes carries into its next window.
  nn::RecurrentState<float> carried = lanes_of(start.carried, shard, config.model.hidden);
  start.carried = {};
  std::vector<bool> restarted;
  const fs::path latest = run / "checkpoints" / "latest";

  nn::ModelWorkspace<float> ws;
  nn::LayerDropout<float> dropout;  // empty unless config.dropout > 0
  std::vector<float> grads(params.size()), batch, noisy, conditioned;
  GradientReducer reducer(comm, params.size(), parallel.bucket_bytes / sizeof(float),
                          static_cast<double>(shard.count) / config.batch);
  nn::GradientsReady gradients_ready;
  if (comm.size() > 1) gradients_ready = [&](std::size_t offset) { reducer.ready_from(offset); };
  std::ofstream log;
  if (lead) log.open(run / "log.jsonl", std::ios::app);
  const auto t0 = std::chrono::steady_clock::now();
  for (long step = state.step + 1; step <= config.steps; ++step) {
    const auto s0 = std::chrono::steady_clock::now();
    if (config.tbptt) {
      sampler.sample_sequential(config.batch, batch, restarted, shard);
      reset_lanes(carried, restarted, config.model.hidden);
    } else {
      sampler.sample(config.batch, batch, shard);
    }
    std::fill(grads.begin(), grads.end(), 0.f);
    // Auto-conditioning's feedback passes are inference: they read the network undropped.
    const float* read = network_input(layout, params, batch, config, step, shard, ws, conditioned, noisy);
    draw_dropout_masks(config, step, shard, dropout);
    reducer.begin(grads.data());
    double loss = nn::model_loss<float>(layout, params.data(), batch.data(), config.seq, shard.count, ws, grads.data(),
                                        config.tbptt ? &carried : nullptr, read, &dropout, gradients_ready);
    const double exchange_s = finish_exchange(comm, reducer, static_cast<double>(shard.count) / config.batch, loss);
    const double norm = clip_gradient_norm(grads, config.optimizer.clip_norm);
    if (!std::isfinite(loss) || !std::isfinite(norm)) {
      // Every rank has the same sums, so every rank stops here: rank 0 says why.
      comm.failure_agreed = true;
      if (!lead) throw PeerFailed(0);
      throw TrainingError(fmt::format("step {}: the loss is {} (gradient norm {}); training stopped. The last good "
                                      "checkpoint is {} (step {})",
                                      step, loss, norm, latest.string(), state.step));
    }
    optimizer_step(config.optimizer, opt, params, grads);
    const auto s1 = std::chrono::steady_clock::now();
    StepReport r;
    r.step = step;
    r.steps = config.steps;
    r.loss = loss;
    r.grad_norm = norm;
    r.frames_per_s = config.batch * config.seq / std::chrono::duration<double>(s1 - s0).count();
    r.elapsed_s = std::chrono::duration<double>(s1 - t0).count();
    r.exchange_wait_s = exchange_s;
    state.step = step;
    if (step % config.val_every == 0 || step == config.steps) {
      const ValidationMetrics vm = metrics_on(layout, params, val_set, shard.count, false, comm);
      // The MDN is judged by its NLL, the regression baseline by its MSE.
      const double val = layout.head.kind == nn::HeadKind::Mdn ? vm.nll : vm.mse;
      if (vm.windows > 0) r.val_mse = vm.mse;
      if (std::isfinite(val)) {
        if (layout.head.kind == nn::HeadKind::Mdn) r.val_nll = val;
        if (val < state.best_val) {
          state.best_val = val;
          state.best_step = step;
          r.best = true;
          on_every_rank(comm, [&] {
            if (lead) save_best(run, layout, params, step, val);
          });
        }
      }
    }
    if (step % config.checkpoint_every == 0 || step == config.steps) {
      state.rng = sampler.rng_state();
      state.lanes = sampler.lanes();
      check_agreement(comm, step, params, state.rng);
      const nn::RecurrentState<float> lanes = gather_lanes(comm, carried);
      on_every_rank(comm, [&] {
        if (lead) save_latest(run, layout, params, opt, state, lanes);
      });
      comm.set_stop_note(fmt::format("The last checkpoint, step {}, is in {}: chor train --resume -o {} continues it "
                                     "(with any number of ranks).",
                                     step, latest.string(), run.string()));
    }
    if (lead && (step % config.log_every == 0 || r.val_mse || step == config.steps))
      log << log_line(r, dims, config.optimizer.lr, comm.size()).dump() << "\n" << std::flush;
    if (lead) report(r);
  }
  RunMetrics metrics = baselines_on(train_seqs, val_set);
  metrics.step = state.step;
  metrics.model = metrics_on(layout, params, val_set, shard.count, false, comm);
  // As many training windows: the train/validation gap.
  metrics.model_on_training =
      metrics_on(layout, params, window_set(train_seqs, config.seq, config.val_windows), shard.count, false, comm);
  on_every_rank(comm, [&] {
    if (!lead) return;
    // Without held-out windows, the last weights are the best we know.
    if (!fs::exists(run / "checkpoints" / "best")) save_best(run, layout, params, state.step, state.best_val);
    write_file_atomic(run / "metrics.json", to_json(metrics).dump(1) + "\n");
  });
  return metrics;
}

// ---------------------------------------------------------------- auto-conditioning

// (See trainer.hpp.) Frames t with (t / N) odd come from the network's own
// prediction at t - 1 (the most likely component's mean, added to the frame
// it read there with a delta target). N forward passes, each on the frames of
// the pass before: after pass k the first k frames of every own segment are
// exactly what a most-likely generation would read. Feeding back unbiased
// samples instead blew up: the network learned wide sigmas on its own
// segments and generation then diverged to kilometres within a minute.
void auto_condition_input(const nn::ModelLayout& layout, const std::vector<float>& params,
                          const std::vector<float>& batch, const TrainConfig& config, nn::ModelWorkspace<float>& ws,
                          std::vector<float>& input) {
  const int T = config.seq, c = config.model.input, N = config.auto_condition;
  const int B = static_cast<int>(batch.size() / (static_cast<std::size_t>(T + 1) * c));  // this rank's windows
  const std::size_t frame = static_cast<std::size_t>(B) * c, outputs = layout.head.outputs();
  input.assign(batch.begin(), batch.begin() + static_cast<std::ptrdiff_t>(T * frame));
  std::vector<float> mean(c);
  std::mt19937_64 unused;  // the most likely mean draws nothing
  for (int pass = 0; pass < N && N < T; ++pass) {
    nn::model_forward<float>(layout, params.data(), input.data(), T, B, ws, nullptr);
    for (int t = N; t < T; ++t) {
      if ((t / N) % 2 == 0) continue;
      for (int b = 0; b < B; ++b) {
        nn::sample_frame(layout.head, ws.z.data() + (static_cast<std::size_t>(t - 1) * B + b) * outputs,
                         {.most_likely = true}, unused, mean.data());
        const float* read = input.data() + (t - 1) * frame + static_cast<std::size_t>(b) * c;
        float* next = input.data() + t * frame + static_cast<std::size_t>(b) * c;
        for (int d = 0; d < c; ++d) next[d] = config.model.delta ? read[d] + mean[d] : mean[d];
      }
    }
  }
}

LoadedModel load_model(const fs::path& run, const std::string& which) {
  const fs::path cfg = run / "config.json";
  if (!fs::exists(cfg)) throw InputError(run.string(), 0, "", "not a chor run folder (no config.json)");
  LoadedModel m;
  m.config = read_json_file(cfg);
  if (json_field<std::string>(m.config, "format", cfg.string()) != "chor.run")
    throw InputError(cfg.string(), 0, "format", "is not 'chor.run'");
  const TrainConfig tc = train_config_from_json(json_field<json>(m.config, "train", cfg.string()), cfg.string());
  m.layout = nn::make_layout(tc.model);
  fs::path weights = run / "checkpoints" / which / "model.safetensors";
  if (!fs::exists(weights)) weights = run / "checkpoints" / "latest" / "model.safetensors";
  const SafeTensorsFile f = load_safetensors(weights);
  m.params = params_from_file(m.layout, f, weights.string());
  const auto it = f.metadata.find("step");
  m.step = it == f.metadata.end() ? 0 : static_cast<long>(parse_count(it->second, weights.string(), "step"));
  return m;
}

}  // namespace chor::train
