// Training chor-rnn on a corpus: random windows, BPTT over each, RMSProp or
// Adam, validation NLL on fixed held-out windows, best and latest checkpoints
// written atomically, and exact resumption.
//
// A run folder:
//   config.json                 model and training settings, corpus skeleton, rate and normalization
//   checkpoints/latest/         model.safetensors, optimizer.safetensors, state.json (step, RNG, best;
//                               with truncated BPTT the lanes' positions, and recurrent.safetensors their state)
//   checkpoints/best/           model.safetensors, state.json (the lowest validation NLL so far)
//   log.jsonl                   one JSON object per logged step
#pragma once
#include <cstdint>
#include <filesystem>
#include <functional>
#include <limits>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "motion/augment.hpp"
#include "motion/coordinates.hpp"
#include "motion/corpus.hpp"
#include "nn/model.hpp"
#include "train/collective.hpp"
#include "train/optimizer.hpp"
#include "train/windows.hpp"

namespace chor::train {

struct TrainConfig {
  nn::ModelConfig model{.input = 75, .hidden = 256, .layers = 3, .mixtures = 20};
  OptimizerConfig optimizer;
  int seq = 64;     // T: frames per window the network is unrolled over
  int batch = 16;   // B: windows per step
  long steps = 1000;
  int val_every = 100;
  int checkpoint_every = 100;
  int log_every = 10;
  int val_windows = 64;  // validation windows (fixed, evenly spread over the held-out clips)
  std::uint64_t seed = 1;
  // Truncated BPTT: each batch lane walks its clip window after window,
  // carrying the LSTM state across (gradients stop at window edges).
  bool tbptt = false;
  // Denoising: the network reads every window with noise added (an offset
  // per window and value of this std, in normalized units, plus half as much
  // per frame) and learns to predict the clean next frame, so it learns to
  // pull drifted frames back, as generation's fed-back samples drift. 0: off.
  double input_noise = 0;
  // Auto-conditioning (acLSTM, Li et al. 2017): each window alternates N
  // frames the network reads from the data with N frames it reads from its
  // own predictions (the most likely mean, fed back; no gradient through the
  // feedback), so it learns to continue from its own output. 0: off.
  int auto_condition = 0;
  // Dropout between the LSTM layers, as PyTorch's nn.LSTM(dropout=p): each
  // output of every layer but the top one is zeroed with this probability
  // before the next layer reads it, the kept ones scaled by 1/(1-p), a fresh
  // mask every step (train/dropout.hpp). Training steps only: validation and
  // the verbs that load a model never drop anything. 0: off (bit for bit the
  // run without it).
  double dropout = 0;
  // A run folder whose best weights start this run instead of fresh ones
  // (fine-tuning: e.g. auto-conditioning a model trained plainly). Its model
  // and normalization must be this run's. Empty: fresh weights.
  std::string init;
  // What a frame the network reads holds (motion/coordinates.hpp): world
  // positions (the paper's), root-relative pose + root velocity, or joint
  // rotations + root motion (decoded by forward kinematics).
  Coordinates coords = Coordinates::World;
  // Copies of the training clips mirrored, turned, played faster and slower
  // (motion/augment.hpp), drawn from `seed`; validation stays real. Off by default.
  AugmentOptions augment;
  void validate() const;
};

nlohmann::json to_json(const TrainConfig& config);
TrainConfig train_config_from_json(const nlohmann::json& j, const std::string& file);

struct StepReport {
  long step = 0, steps = 0;
  double loss = 0;           // mean NLL per frame of this step's batch
  double grad_norm = 0;      // before clipping
  double frames_per_s = 0;   // B*T per second of this step (forward, backward, update)
  double elapsed_s = 0;
  std::optional<double> val_nll;  // when validated at this step (MDN)
  std::optional<double> val_mse;  // when validated at this step
  bool best = false;
  double exchange_wait_s = 0;  // data-parallel: waiting for the gradient sums after the backward pass
};

// How a run is spread over the ranks of a job (train/collective.hpp): each
// rank takes its shard of every batch (windows.hpp), the gradients are summed
// bucket by bucket during the backward pass (gradient_reducer.hpp), every rank
// applies the same update, and rank 0 alone writes the run folder.
struct DataParallel {
  Collective* comm = nullptr;             // null: this process alone
  std::size_t bucket_bytes = 4u << 20;    // gradients per sum
};

// The frames the network reads in a training step under auto-conditioning
// [T, B, c], from the step's windows `batch` [T+1, B, c] (config.auto_condition > 0;
// B: this rank's windows, from batch's size).
void auto_condition_input(const nn::ModelLayout& layout, const std::vector<float>& params,
                          const std::vector<float>& batch, const TrainConfig& config, nn::ModelWorkspace<float>& ws,
                          std::vector<float>& input);

class TrainingError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A model on the validation windows of `frames` (seq + 1 frames each, at most
// max_windows): the mean NLL per frame (MDN only, else NaN), and the mean
// squared error per value of its point prediction (the mixture's mean) of
// frames 2..T of every window, the frames constant velocity can predict too.
struct ValidationMetrics {
  double nll = std::numeric_limits<double>::quiet_NaN();
  double mse = std::numeric_limits<double>::quiet_NaN();
  std::size_t windows = 0;
};
// bf16: the forward pass in bfloat16 products (nn::ModelWorkspace::bf16).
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

// `corpus` is as imported (positions); with config.augment its training clips
// gain their copies first (augment_corpus), then training and validation read
// it in config.coords (model_frames with a FrameCodec: InputError naming
// `corpus_path` when the corpus cannot be read so, as rotations without rest
// offsets), and config.json records that normalization.
// Trains from scratch (run must not hold a run yet, or replace) or resumes
// from run/checkpoints/latest (config from run/config.json, `steps` may grow).
// `report` is called after every step (on rank 0 of a job). Throws ParameterError / InputError,
// and TrainingError when the loss turns NaN (the last checkpoint stays good).
// In a job of several ranks every rank calls it with the same arguments; an
// error only some ranks meet is thrown there, PeerFailed on the others.
RunMetrics train(const Corpus& corpus, const std::string& corpus_path, const TrainConfig& config,
                 const std::filesystem::path& run, bool resume, const std::function<void(const StepReport&)>& report,
                 const DataParallel& parallel = {});

// The run folder's config.json and a checkpoint's parameters, for the verbs that load a model.
struct LoadedModel {
  nn::ModelLayout layout;
  std::vector<float> params;
  nlohmann::json config;  // config.json as written
  long step = 0;
};
LoadedModel load_model(const std::filesystem::path& run, const std::string& which = "best");

}  // namespace chor::train
