// A trained run as every verb that dances with it reads it: the network of a
// run folder (run_folder.hpp) and what its frames mean, the corpus skeleton,
// rate and normalization it was trained with (config.json, run_config.hpp).
#pragma once
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "model/run_config.hpp"
#include "model/run_folder.hpp"
#include "motion/coordinates.hpp"
#include "motion/corpus.hpp"
#include "motion/skeleton.hpp"

namespace chor::model {

// A partner model's roles (config.json's train.partner, run_config.hpp) and
// how far its follower strays before it is drawn back, metres (config.json's
// partner_reach_m, which chor train measures on its couples; 0: runs before it).
// A baseline 1 model (leader_zeroed) reads as velocity_from_leader = false: it hears nothing.
struct PartnerModel : PartnerRoles {
  double reach_m = 0;
};

struct Model {
  std::filesystem::path run;
  std::string checkpoint;       // the one read (LoadedModel::checkpoint): "best", or "latest" (asked, or best's fallback)
  LoadedModel network;          // layout, parameters, config.json
  Skeleton skeleton;
  std::string skeleton_name;    // "kinect25" or "native"
  double fps = 30;
  Coordinates coords = Coordinates::World;  // what its frames hold (before normalization)
  int root = 0;                 // the skeleton's root joint
  Normalization normalization;  // the model reads and predicts (x - mean) / std of its frames (a vocabulary's codes: mean 0, std 1)
  // The joints its training dance keeps straight (config.json's stiff_joints),
  // which --rigid keeps straight; empty for runs written before it: then the prime's.
  std::vector<bool> stiff_joints;
  // A partner model (config.json "kind": "partner", train/partner_frames.hpp)
  // dances beside a leader it reads and never generates; none: a solo model.
  std::optional<PartnerModel> partner;
  // A movement vocabulary (config.json "kind": "vocabulary", issue 32): its
  // network is the VAE's whole layout, its decoder reading a phrase's code.
  std::optional<VocabularyShape> vocabulary;
};

// A partner's pulls (partner_encoding.hpp) move its root's velocity over the
// floor in world axes, as world and root-relative frames hold it; a rotation
// frame holds it in the dancer's own heading, so no partner model has one.
inline constexpr const char* kRotationsPartner =
    "--coords rotations: a partner model's root is pulled towards its leader in world axes, which a rotation frame "
    "does not hold (its root moves in the dancer's heading); train it with --coords root-relative or world";

// `checkpoint` is "best" or "latest" (ParameterError naming --checkpoint
// otherwise). Throws InputError naming the file and field when the run is unreadable.
Model load_run(const std::filesystem::path& run, const std::string& checkpoint = "best");

}  // namespace chor::model
