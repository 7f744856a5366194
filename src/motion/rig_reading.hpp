// Putting a rig on Kinect25 by what its joint names mean (joint_names.hpp)
// rather than by a convention's table, checked against the rig's structure:
// each chain's main joint is its shallowest joint of that part and side,
// helper bones aside; the pelvis is where the legs meet; and a joint named
// for one side must lie on that side of the body, the body's left taken from
// which way its toes point in the rest pose. joint_conventions.cpp uses it
// where no convention fits.
#pragma once
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "motion/point.hpp"
#include "motion/skeleton.hpp"

namespace chor {

using JointBlend = std::map<std::size_t, double>;  // source joint -> weight

// How sure a placement is (chor import --show-map).
constexpr double kConventionName = 1.0;  // a convention table's name
constexpr double kSynonym = 0.9;         // a synonym whose side the toes confirm
constexpr double kUnchecked = 0.8;       // a synonym with no toes to face by, or a chain's order read for it
constexpr double kStructure = 0.7;       // where the tree alone puts it
constexpr double kDisputed = 0.6;        // a name the structure would have put elsewhere
constexpr double kSynthesised = 0.5;     // from placed Kinect joints around it

// How one Kinect joint is placed on a source rig.
struct Placement {
  JointBlend blend;
  std::string rule;       // for chor import --show-map
  bool by_name = false;   // placed on source joints (not synthesised from placed Kinect joints)
  double confidence = kConventionName;
};
using Placements = std::vector<std::optional<Placement>>;  // by Kinect25 joint

struct RigReading {
  Placements placed;                  // what the names place
  std::vector<std::string> problems;  // what they could not decide, or what the structure contradicts
};

RigReading read_rig_by_meaning(const Skeleton& source);

// Joints of `placed` named for one side that lie on the body's other side, as
// messages (empty when they agree, or when the rest pose has no toes to face by).
std::vector<std::string> side_contradictions(const Skeleton& source, const Placements& placed);

// Each joint's rest position (metres), from the root's along the rest offsets.
std::vector<Point3> rest_positions(const Skeleton& s);

}  // namespace chor
