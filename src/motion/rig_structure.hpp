// Putting a rig on Kinect25 by its structure alone, for rigs whose joint
// names say nothing ("b001", "b002" ...): from the tree and the rest pose
// (Y up), the feet are the lowest leaves of two branches, the pelvis is where
// those legs meet, the head is the highest leaf, and each arm is the branch
// off the spine that reaches farthest to its side. Along each chain the
// joints are taken by order and segment length (the ankle ends the last
// downward segment, the knee is halfway down, the elbow splits the arm as an
// upper arm and forearm do), and left and right come from the body's facing,
// which way its toes point.
#pragma once
#include "motion/rig_reading.hpp"

namespace chor {

RigReading read_rig_by_structure(const Skeleton& source);

}  // namespace chor
