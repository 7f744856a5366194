// Training chor-rnn on a corpus: random windows (or lanes walking their
// clips), BPTT over each, RMSProp or Adam, validation on fixed held-out
// windows, best and latest checkpoints written atomically (run_folder.hpp),
// and exact resumption, alone or as one rank of a data-parallel job.
//
// Its parts: the settings (train_config.hpp), the run folder
// (run_folder.hpp), validation and the baselines (validation.hpp), where a
// run starts from (starting_point.hpp), what the network reads in a step
// (training_input.hpp), and the loop (trainer.cpp).
#pragma once
#include <cstddef>
#include <filesystem>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>

#include "motion/corpus.hpp"
#include "train/collective.hpp"
#include "train/train_config.hpp"
#include "train/validation.hpp"

namespace chor::train {

struct StepReport {
  long step = 0, steps = 0;
  double loss = 0;           // mean NLL per frame of this step's batch
  double grad_norm = 0;      // before clipping
  double frames_per_s = 0;   // B*T per second of this step (forward, backward, update)
  double elapsed_s = 0;
  std::optional<double> val_nll;  // when validated at this step (MDN)
  std::optional<double> val_mse;  // when validated at this step
  // A vocabulary (issue 32): the step's KL per phrase and its weight; the held-out KL when validated.
  std::optional<double> kl, beta, val_kl;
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

class TrainingError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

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

}  // namespace chor::train
