// Retargeting a recorded skeleton onto another joint set by a joint-name map:
// each target joint is the mean (or a weighted sum) of source joints. This is
// how a BVH skeleton becomes the canonical Kinect v2 25-joint frame; the map
// comes from a file or from the naming conventions (joint_conventions.hpp).
#pragma once
#include <filesystem>
#include <string>
#include <vector>

#include "motion/clip.hpp"

namespace chor {

// One target joint: the mean of its source joints, or with weights (summing
// to 1) their weighted sum, which places a joint the source lacks, such as a
// hand tip along the forearm beyond the wrist.
struct MappedJoint {
  std::string target;
  std::vector<std::string> sources;
  std::vector<double> weights;  // empty: the mean
  std::string rule;             // how it was chosen, for chor import --show-map
  double confidence = 1;        // how sure that choice is (rig_reading.hpp's Placement)
};

struct JointMap {
  std::string name;  // "cmu", a naming convention, or the JSON file it came from, for errors
  std::vector<MappedJoint> targets;
};

// A map from a JSON object {"TargetJoint": "sourceJoint" | ["a", "b", ...], ...}.
JointMap load_joint_map(const std::filesystem::path& path);
JointMap parse_joint_map(const std::string& json_text, const std::string& name);

// The clip on `target`'s joints. Rest offsets come from the source's rest pose
// where it has one; confidence is the least of the source joints'. Throws
// InputError naming the map and joint when the map does not fit either skeleton.
Clip retarget(const Clip& source, const Skeleton& target, const JointMap& map);

// A target joint as a weighted sum of source joints.
struct Blend {
  std::vector<std::size_t> joints;
  std::vector<double> weights;
};

// retarget's arithmetic one frame at a time, the map resolved once (chor
// live maps each frame of a stream as it comes). The InputErrors are
// retarget's, naming `source_name` for a source joint the map needs.
class FrameRetarget {
 public:
  FrameRetarget(const Skeleton& source, const std::string& source_name, const Skeleton& target, const JointMap& map);
  // `in` [source joints * 3] -> `out` [target joints * 3].
  void apply(const float* in, float* out) const;
  std::size_t source_joints() const { return source_joints_; }

 private:
  std::vector<Blend> blends_;
  std::size_t source_joints_;
};

}  // namespace chor
