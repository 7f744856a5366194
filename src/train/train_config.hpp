// A training run's settings (TrainConfig) and their JSON, config.json's
// "train" object: what a resumed run, fine-tuning and every verb that loads
// a model rebuild the run from.
#pragma once
#include <cstdint>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "motion/augment.hpp"
#include "motion/coordinates.hpp"
#include "model/run_config.hpp"
#include "nn/model.hpp"
#include "train/optimizer.hpp"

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
  // A partner model (issue 16, train/partner_frames.hpp): trained on a couple
  // corpus, it dances the follower beside an observed leader, in these roles
  // (model/run_config.hpp: who leads, whether it hears the leader, where the
  // follower's floor position and velocity come from; a follower placed from
  // or moving with its leader needs root-relative frames). None: a solo model.
  std::optional<model::PartnerRoles> partner;
  // A movement vocabulary (issue 32, train/vocabulary_objective.hpp): a
  // recurrent VAE whose decoder is `model` reading each phrase's latent code;
  // windows of seq frames hold seq / phrase_frames phrases. None: chor-rnn.
  std::optional<model::VocabularyShape> vocabulary;
  // Mixed precision (issue 35): the big products of every training pass in
  // bfloat16 with float32 sums (AVX512_BF16; nn::ModelWorkspace::bf16); the
  // weights, optimizer state, cell state and loss stay float32.
  bool bf16 = false;
  void validate() const;

 private:
  void validate_vocabulary() const;
};

nlohmann::json to_json(const TrainConfig& config);
TrainConfig train_config_from_json(const nlohmann::json& j, const std::string& file);

}  // namespace chor::train
