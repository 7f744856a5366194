// A model on fixed held-out windows, and the paper's baselines on the same
// windows: what training validates with, metrics.json reports and chor eval
// compares (the model's NLL against the previous frame's Gaussian, its MSE
// against constant velocity's).
#pragma once
#include <limits>
#include <vector>

#include <nlohmann/json.hpp>

#include "nn/model.hpp"
#include "train/collective.hpp"
#include "train/windows.hpp"

namespace chor::train {

// A model on the validation windows of `frames` (seq + 1 frames each, at most
// max_windows): the mean NLL per frame (MDN only, else NaN), and the mean
// squared error per value of its point prediction (the mixture's mean) of
// frames 2..T of every window, the frames constant velocity can predict too.
struct ValidationMetrics {
  double nll = std::numeric_limits<double>::quiet_NaN();
  double mse = std::numeric_limits<double>::quiet_NaN();
  std::size_t windows = 0;
};
// bf16: the forward pass in bfloat16 products (nn::Precision::BFloat16).
// A Corpus passes as its own frames (ModelFrames's implicit constructor).
ValidationMetrics validation_metrics(const nn::ModelLayout& layout, const std::vector<float>& params,
                                     const ModelFrames& frames, int seq, int max_windows, int batch, bool bf16 = false);
double validation_nll(const nn::ModelLayout& layout, const std::vector<float>& params, const ModelFrames& frames,
                      int seq, int max_windows, int batch, bool bf16 = false);

// The paper's eq. (7) baseline, x_{t+1} = 2 x_t - x_{t-1} (no training): its
// mean squared error per value on the same frames as validation_metrics.
double constant_velocity_mse(const ModelFrames& frames, int seq, int max_windows);

// The model beside the baselines on the same validation windows, as written
// to run/metrics.json at the end of training.
struct RunMetrics {
  long step = 0;
  ValidationMetrics model;
  // The same measures on as many fixed windows of the training clips
  // (the train/validation gap: model.nll - model_on_training.nll).
  ValidationMetrics model_on_training;
  double constant_velocity_mse = std::numeric_limits<double>::quiet_NaN();
  double previous_frame_nll = std::numeric_limits<double>::quiet_NaN();
};
RunMetrics baseline_metrics(const ModelFrames& frames, int seq, int max_windows);
nlohmann::json to_json(const RunMetrics& m);

// The MDN's other yardstick: an isotropic Gaussian centred on the
// previous frame (x_{t+1} ~ N(x_t, s^2 I), s^2 fitted on the training frames),
// mean NLL per frame on the same validation windows as validation_nll.
double previous_frame_gaussian_nll(const ModelFrames& frames, int seq, int max_windows);

// ---------------------------------------------------------------- for the trainer

// Fixed windows of one split (the held-out clips for validation), normalized
// once per run rather than at every validation.
struct WindowSet {
  Sequences seqs;
  std::vector<WindowRef> refs;
  int seq = 0;
};
WindowSet window_set(Sequences seqs, int seq, int max_windows);
WindowSet validation_set(const ModelFrames& frames, int seq, int max_windows);

// Each rank of a job measures its share of the windows; the sums are the job's.
// bf16: the forward passes in bfloat16 products (nn::Precision::BFloat16).
ValidationMetrics metrics_on(const nn::ModelLayout& layout, const std::vector<float>& params, const WindowSet& v,
                             int batch, bool bf16 = false, Collective& comm = single_process());
// The baselines on `v`, the previous frame's Gaussian fitted on `train`.
RunMetrics baselines_on(const Sequences& train, const WindowSet& v);

}  // namespace chor::train
