// A trained run as every verb that dances with it reads it: the network of a
// run folder (run_folder.hpp) and what its frames mean, the corpus skeleton,
// rate and normalization it was trained with (config.json, run_config.hpp).
#pragma once
#include <filesystem>
#include <string>
#include <vector>

#include "model/run_folder.hpp"
#include "motion/coordinates.hpp"
#include "motion/corpus.hpp"
#include "motion/skeleton.hpp"

namespace chor::model {

struct Model {
  std::filesystem::path run;
  std::string checkpoint;       // the one read (LoadedModel::checkpoint): "best", or "latest" (asked, or best's fallback)
  LoadedModel network;          // layout, parameters, config.json
  Skeleton skeleton;
  std::string skeleton_name;    // "kinect25" or "native"
  double fps = 30;
  Coordinates coords = Coordinates::World;  // what its frames hold (before normalization)
  int root = 0;                 // the skeleton's root joint
  Normalization normalization;  // the model reads and predicts (x - mean) / std of its frames
  // The joints its training dance keeps straight (config.json's stiff_joints),
  // which --rigid keeps straight; empty for runs written before it: then the prime's.
  std::vector<bool> stiff_joints;
  // A partner model (config.json "kind": "partner", train/partner_frames.hpp)
  // dances beside a leader it reads and never generates; leader_zeroed: baseline 1's, which reads zeros.
  bool partner = false;
  bool leader_zeroed = false;
  int leader = 0;  // which dancer of a couple corpus's takes led in training (0: A)
  bool root_from_leader = false;  // its root's floor offset from the leader, not its velocity (PartnerRoles)
  bool velocity_from_leader = false;  // its root's velocity relative to the leader's (PartnerRoles)
  double reach_m = 0;  // how far it strays before it is drawn back (config.json partner_reach_m); 0: runs before it
};

// `checkpoint` is "best" or "latest" (ParameterError naming --checkpoint
// otherwise). Throws InputError naming the file and field when the run is unreadable.
Model load_run(const std::filesystem::path& run, const std::string& checkpoint = "best");

}  // namespace chor::model
