// Retargeting a recorded skeleton onto another joint set by a joint-name map:
// each target joint is the mean position of one or more source joints. This
// is how a BVH skeleton becomes the canonical Kinect v2 25-joint frame.
#pragma once
#include <filesystem>
#include <string>
#include <vector>

#include "motion/clip.hpp"

namespace chor {

struct JointMap {
  std::string name;  // "cmu" or the JSON file it came from, for errors
  // For each target joint (by name): the source joints whose mean it is.
  std::vector<std::pair<std::string, std::vector<std::string>>> targets;
};

// The built-in map from the CMU naming of ../shared/data/cmu-dance to Kinect25.
const JointMap& cmu_to_kinect25_map();

// A map from a JSON object {"TargetJoint": "sourceJoint" | ["a", "b", ...], ...}.
JointMap load_joint_map(const std::filesystem::path& path);
JointMap parse_joint_map(const std::string& json_text, const std::string& name);

// The clip on `target`'s joints. Rest offsets come from the source's rest pose
// where it has one; confidence is the least of the source joints'. Throws
// InputError naming the map and joint when the map does not fit either skeleton.
Clip retarget(const Clip& source, const Skeleton& target, const JointMap& map);

}  // namespace chor
