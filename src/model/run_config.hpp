// What a run folder's config.json says of its model, read by every verb that
// loads one (model.hpp) and written by chor train within its "train" object
// (train/train_config.hpp, which reads and writes the rest: the optimizer,
// windows, augmentation).
//   train.model        the network's shape: nn::ModelConfig
//   train.coordinates  what its frames hold: world, root-relative or rotations
//   train.partner      a partner model's roles (absent: a solo model)
//   train.vocabulary   a vocabulary's VAE and its loss terms (absent: not a vocabulary)
#pragma once
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "motion/coordinates.hpp"
#include "nn/model.hpp"
#include "nn/vae.hpp"

namespace chor::model {

// Who leads a couple and what the follower reads of it (issue 16).
struct PartnerRoles {
  int leader = 0;             // dancer 0 (A) leads, dancer 1 (B) follows; 1: the other way round
  bool leader_zeroed = false;  // baseline 1: the leader's values are all zero, so the model dances alone
  bool root_from_leader = false;  // the follower's frame also holds its floor offset from anchor_of (partner_encoding.hpp)
  bool velocity_from_leader = false;  // its root's velocity is relative to the leader's (with_leader_step)
};

// A movement vocabulary (issue 32): a recurrent VAE whose decoder is the run's
// model reading a latent code beside every frame of a phrase (nn/vae.hpp).
struct VocabularyShape {
  int latent = 32;             // z's values
  int encoder_hidden = 256;
  int phrase_frames = 30;      // P, at the run's rate
  bool bidirectional = true;
  double beta = 1;             // the KL term's weight, reached after kl_anneal_steps
  double free_bits = 0.25;     // nats per latent dimension, under which KL is not pushed down
  long kl_anneal_steps = 1000;  // beta rises linearly from 0 over these steps (0: at once)
  int symbols = 48;            // K: symbols learned from the training phrases' codes (symbols.hpp)
};

// The VAE of a run whose frames the model `frame` reads (its condition 0): its decoder reads z beside them.
nn::VaeConfig vae_config(const nn::ModelConfig& frame, const VocabularyShape& shape);

// train.vocabulary: none unless the run is a vocabulary; InputError naming the field.
std::optional<VocabularyShape> vocabulary_from_json(const nlohmann::json& train, const std::string& file);
nlohmann::json to_json(const VocabularyShape& shape);

// train.model; InputError naming `file` and the field.
nn::ModelConfig model_config_from_json(const nlohmann::json& train, const std::string& file);
nlohmann::json to_json(const nn::ModelConfig& model);  // train.model

// train.coordinates ("world" when absent); InputError naming it when unknown.
Coordinates coordinates_from_json(const nlohmann::json& train, const std::string& file);

// train.partner: none for a solo model; InputError naming the field.
std::optional<PartnerRoles> partner_roles_from_json(const nlohmann::json& train, const std::string& file);
// train.partner's object. Only a follower placed from or moving with its
// leader says so: earlier partner runs' config.json stay as they were.
nlohmann::json to_json(const PartnerRoles& roles);

}  // namespace chor::model
