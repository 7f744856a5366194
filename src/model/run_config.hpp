// What a run folder's config.json says of its model, read by every verb that
// loads one (model.hpp) and written by chor train within its "train" object
// (train/train_config.hpp, which reads and writes the rest: the optimizer,
// windows, augmentation).
//   train.model        the network's shape: nn::ModelConfig
//   train.coordinates  what its frames hold: world, root-relative or rotations
//   train.partner      a partner model's roles (absent: a solo model)
#pragma once
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "motion/coordinates.hpp"
#include "nn/model.hpp"

namespace chor::model {

// Who leads a couple and what the follower reads of it (issue 16).
struct PartnerRoles {
  int leader = 0;             // dancer 0 (A) leads, dancer 1 (B) follows; 1: the other way round
  bool leader_zeroed = false;  // baseline 1: the leader's values are all zero, so the model dances alone
  bool root_from_leader = false;  // the follower's frame also holds its floor offset from anchor_of (partner_encoding.hpp)
  bool velocity_from_leader = false;  // its root's velocity is relative to the leader's (with_leader_step)
};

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
