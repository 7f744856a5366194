// Putting a BVH skeleton on Kinect25 with no map file: the joint names are
// matched against the common naming conventions (CMU, Mixamo, the
// Hips/UpperArm_L game-rig family, Blender and Unreal's .L/_l suffixes,
// Kinect's own, SMPL's), the tree's structure breaking ties, and the Kinect
// joints a rig lacks (hand tips and thumbs without fingers, a missing
// SpineMid) are synthesised from the joints around them.
#pragma once
#include <string>
#include <vector>

#include "motion/retarget.hpp"
#include "motion/skeleton.hpp"

namespace chor {

struct MapChoice {
  JointMap map;                          // its name is the convention's
  int by_name = 0;                       // Kinect joints placed by a source joint's name
  std::vector<std::string> synthesised;  // Kinect joints placed from the joints around them
};

// The best-fitting convention's map from `source` to Kinect25. Throws
// InputError naming `file` when no convention places the body's core joints
// (listing the joints it could not place and the nearest names it saw), or
// when two conventions fit equally well with different maps.
MapChoice kinect25_map_for(const Skeleton& source, const std::string& file);

// The map as a table for chor import --show-map: each Kinect joint, its
// source joints and the rule that chose them.
std::string describe(const MapChoice& choice);

// A joint name as the conventions compare it: without a namespace prefix
// ("mixamorig:", "Armature|") or Rigify's "DEF-", lower case, without
// separators ('_', '.', '-', ' '), so that "UpperArm_L", "upper_arm.L" and
// "upperarm_l" agree.
std::string normalized_joint_name(const std::string& name);

}  // namespace chor
