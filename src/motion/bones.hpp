// Bone lengths of frames of joint positions, and holding a frame to given
// lengths: a generated frame whose joints drifted apart is put back on the
// skeleton, each bone keeping its direction.
#pragma once
#include <vector>

#include "motion/clip.hpp"
#include "motion/skeleton.hpp"

namespace chor {

// Per joint, the distance to its parent in one frame [joints * 3] (the root: 0).
std::vector<double> bone_lengths(const Skeleton& skeleton, const float* frame);

// Per joint, the median of that bone's length over the clip's frames.
std::vector<double> median_bone_lengths(const Clip& clip);

// Joints with every parent before its children (the root first).
std::vector<int> parents_first(const Skeleton& skeleton);

// Moves the joints of `frame` [joints * 3] so that every bone has its length in
// `lengths`, keeping the root and each bone's direction (from the parent as
// it was before the move). A bone of zero length keeps the direction it has
// in `previous` (a frame already held), or points up without one.
class BoneHolder {
 public:
  BoneHolder(const Skeleton& skeleton, std::vector<double> lengths);
  void hold(float* frame, const float* previous) const;

 private:
  std::vector<int> parents_, order_;
  std::vector<double> lengths_;
  mutable std::vector<float> original_;
};

}  // namespace chor
