// One training step's arithmetic, which chor train runs (trainer.cpp) and
// chor bench times (cli/cmd_bench.cpp), so that the bench measures the step
// that trains: the loss and its gradient over this rank's windows, their sums
// over the job (in buckets during the backward pass, gradient_reducer.hpp),
// clipping, and the optimizer's update.
#pragma once
#include <functional>
#include <vector>

#include "nn/model.hpp"
#include "train/collective.hpp"
#include "train/gradient_reducer.hpp"
#include "train/optimizer.hpp"

namespace chor::train {

// The network a step moves on and the buffers it reuses, all the caller's.
struct StepState {
  const nn::ModelLayout& layout;
  std::vector<float>& params;     // [parameters], updated
  std::vector<float>& grads;      // [parameters], overwritten
  OptimizerState& opt;
  nn::ModelWorkspace<float>& ws;
};

// What the network reads this step.
struct StepInput {
  const float* batch = nullptr;  // [seq + 1, windows, dims]: the frames, and the targets
  int seq = 0, windows = 0;      // T, and this rank's windows (its shard of the batch)
  double share = 1;              // windows / the global batch: the weight of this rank's loss
  nn::RecurrentState<float>* carried = nullptr;     // truncated BPTT: from and into the lanes' state
  const float* read = nullptr;   // what the network reads, when not `batch` (auto-conditioning, denoising)
  const nn::LayerDropout<float>* dropout = nullptr;
  // Another loss than chor-rnn's over the same windows (a vocabulary's VAE,
  // vocabulary_objective.hpp): the loss from (params, grads += its gradient).
  const std::function<double(const float*, float*)>* objective = nullptr;
};

struct StepResult {
  double loss = 0;        // the whole batch's: the ranks' losses summed, weighted by their shares
  double grad_norm = 0;   // of the summed gradient, before clipping
  double exchange_s = 0;  // waiting for the sums after the backward pass; 0 alone
};

// `ready` starts the reducer's sums during the backward pass (empty: all
// after it). `check` sees the loss and norm before the update and may throw
// to stop it (chor train's guard against a loss turned NaN).
StepResult training_step(StepState& s, const OptimizerConfig& optimizer, const StepInput& in, Collective& comm,
                         GradientReducer& reducer, const nn::GradientsReady& ready,
                         const std::function<void(const StepResult&)>& check = {});

}  // namespace chor::train
