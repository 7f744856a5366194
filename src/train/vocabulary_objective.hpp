// What a vocabulary run (chor train --vocabulary, issue 32) computes where a
// chor-rnn run computes its model's loss: the recurrent VAE's (nn/vae.hpp)
// over each step's windows of seq / P phrases, and its held-out figures.
// The sampling noise of window g at step s is drawn from (seed, s, g) alone,
// so a resumed run and a job of any number of ranks draw what one run does.
// KL's weight rises from 0 to beta over the first kl_anneal_steps (KL
// annealing, Bowman et al. 2016) and free bits hold each dimension's KL under
// its allowance, against posterior collapse. In a job, each rank's free bits
// are over its share of the batch. With --auto-condition or --input-noise the
// decoder reads its window as a chor-rnn model reads its own (partly its own
// predictions, and/or noisy: train/training_input.hpp), with z as it is; the
// encoder reads the phrases as they are.
#pragma once
#include <cstdint>
#include <vector>

#include "model/run_config.hpp"
#include "nn/vae.hpp"
#include "train/collective.hpp"
#include "train/train_config.hpp"
#include "train/validation.hpp"
#include "train/windows.hpp"

namespace chor::train {

// Held-out figures with each phrase's posterior mean as its code.
struct VocabularyMetrics {
  std::size_t windows = 0, phrases = 0;
  double nll = std::numeric_limits<double>::quiet_NaN();           // per frame, with each phrase's own z
  double kl = std::numeric_limits<double>::quiet_NaN();            // nats a phrase
  double nll_shuffled = std::numeric_limits<double>::quiet_NaN();  // with another phrase's z (rotated by one)
  double nll_zero = std::numeric_limits<double>::quiet_NaN();      // with z = 0
  int active_units = 0;  // dimensions whose posterior mean varies over phrases (variance > 0.01; Burda et al. 2016)
  // What the best checkpoint is chosen by: the negative ELBO per frame, nll + kl / P.
  double bound(int phrase_frames) const { return nll + kl / phrase_frames; }
};
nlohmann::json to_json(const VocabularyMetrics& m);

class VocabularyObjective {
 public:
  // config.vocabulary must be set (config.validate() has checked it).
  VocabularyObjective(const TrainConfig& config, double fps);
  const nn::VaeLayout& layout() const { return layout_; }
  double fps() const { return fps_; }  // the corpus's: the symbols' phrases are at it
  // The weight of KL at `step` (1-based).
  double beta_at(long step) const;
  // This rank's windows [seq + 1, shard.count, c] at `step`: the loss, its gradient into grads (+=).
  nn::VaeLoss loss(const float* params, const float* batch, Shard shard, long step, float* grads);
  // The held-out windows' figures, each rank measuring its share; `full` adds the shuffled and zero codes and the
  // active units (the run's final metrics), else the NLL and KL alone (every validation).
  VocabularyMetrics metrics(const std::vector<float>& params, const WindowSet& v, int batch, bool full,
                            Collective& comm);

 private:
  int phrases_in(int frames) const { return frames / layout_.config.phrase; }
  void draw_noise(Shard shard, long step);
  nn::VaeLayout layout_;
  model::VocabularyShape shape_;
  TrainConfig decoder_training_;  // the run's settings, as the decoder's own: its model, K*P frames a window
  int seq_;
  std::uint64_t seed_;
  double fps_;
  nn::VaeWorkspace<float> ws_;
  std::vector<float> eps_;
  nn::ModelWorkspace<float> feedback_;        // auto-conditioning's forward passes
  std::vector<float> conditioned_, noisy_;  // what the decoder reads, when not its window
};

}  // namespace chor::train
