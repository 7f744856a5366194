#include "train/validation.hpp"

#include <algorithm>
#include <cmath>

#include "nn/packed_model.hpp"

namespace chor::train {

using nlohmann::json;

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
                             int batch, bool bf16, Collective& comm) {
  ValidationMetrics m;
  m.windows = v.refs.size();
  if (v.refs.empty()) return m;
  // Packed once for all the call's batches.
  const nn::PackedModel packed(layout, params.data(), bf16 ? nn::Precision::BFloat16 : nn::Precision::Float32);
  nn::ModelWorkspace<float> ws;
  std::vector<float> x;
  const std::size_t dims = static_cast<std::size_t>(v.seqs.dims), predicted = static_cast<std::size_t>(v.seqs.predicted());
  const Shard mine = shard_of(static_cast<int>(v.refs.size()), comm.rank(), comm.size());
  const std::size_t end = static_cast<std::size_t>(mine.first + mine.count);
  double sums[3] = {0, 0, 0};  // NLL of the windows, squared errors, values
  for (std::size_t first = static_cast<std::size_t>(mine.first); first < end; first += static_cast<std::size_t>(batch)) {
    const std::size_t count = std::min(end - first, static_cast<std::size_t>(batch));
    gather_windows(v.seqs, v.refs, first, count, v.seq + 1, x);
    sums[0] += nn::model_loss(packed, x.data(), v.seq, static_cast<int>(count), ws) * static_cast<double>(count);
    const std::vector<float>& pred = nn::point_predictions(layout, x.data(), v.seq, static_cast<int>(count), ws);
    // Row t predicts the first `predicted` values of x[t+1]; from t = 1 on,
    // so that constant velocity has x[t-1].
    for (std::size_t row = count; row < pred.size() / predicted; ++row)
      for (std::size_t k = 0; k < predicted; ++k, ++sums[2]) {
        const double d = pred[row * predicted + k] - x[(row + count) * dims + k];
        sums[1] += d * d;
      }
  }
  comm.sum(sums, 3);
  if (layout.head.kind == nn::HeadKind::Mdn) m.nll = sums[0] / static_cast<double>(v.refs.size());
  m.mse = sums[2] > 0 ? sums[1] / sums[2] : m.mse;
  return m;
}

// ---------------------------------------------------------------- baselines

namespace {

// The baselines predict what the model predicts: a partner's own values, not its leader's.
double constant_velocity_on(const WindowSet& v) {
  const std::size_t dims = static_cast<std::size_t>(v.seqs.dims), predicted = static_cast<std::size_t>(v.seqs.predicted());
  double sq = 0, values = 0;
  for (const WindowRef& r : v.refs) {
    const float* f = v.seqs.frames[r.clip].data() + r.start * dims;
    for (int t = 1; t < v.seq; ++t)
      for (std::size_t k = 0; k < predicted; ++k, ++values) {
        const double d = 2.0 * f[t * dims + k] - f[(t - 1) * dims + k] - f[(t + 1) * dims + k];
        sq += d * d;
      }
  }
  return values > 0 ? sq / values : std::numeric_limits<double>::quiet_NaN();
}

// Per-dimension variance of the frame-to-frame motion of the training clips.
double motion_variance(const Sequences& train) {
  const std::size_t dims = static_cast<std::size_t>(train.dims), predicted = static_cast<std::size_t>(train.predicted());
  double sq = 0, n = 0;
  for (const auto& f : train.frames)
    for (std::size_t i = dims; i < f.size(); ++i) {
      if (i % dims >= predicted) continue;
      sq += (f[i] - f[i - dims]) * static_cast<double>(f[i] - f[i - dims]);
      ++n;
    }
  return sq / n;
}

double previous_frame_on(double var, const WindowSet& v) {
  if (v.refs.empty()) return std::numeric_limits<double>::quiet_NaN();
  const std::size_t dims = static_cast<std::size_t>(v.seqs.dims), predicted = static_cast<std::size_t>(v.seqs.predicted());
  double total = 0, frames = 0;
  for (const WindowRef& r : v.refs) {
    const float* f = v.seqs.frames[r.clip].data() + r.start * dims;
    for (int t = 1; t <= v.seq; ++t, ++frames) {
      double d2 = 0;
      for (std::size_t k = 0; k < predicted; ++k) d2 += std::pow(f[t * dims + k] - f[(t - 1) * dims + k], 2);
      total += 0.5 * static_cast<double>(predicted) * std::log(2 * M_PI * var) + d2 / (2 * var);
    }
  }
  return total / frames;
}

}  // namespace

RunMetrics baselines_on(const Sequences& train, const WindowSet& v) {
  RunMetrics m;
  m.constant_velocity_mse = constant_velocity_on(v);
  m.previous_frame_nll = previous_frame_on(motion_variance(train), v);
  return m;
}

// ---------------------------------------------------------------- on a corpus's frames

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

}  // namespace chor::train
