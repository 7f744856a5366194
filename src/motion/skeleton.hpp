// A skeleton: named joints in a tree with one root, or two trees for a couple
// (motion/couple_clip.hpp). BVH skeletons list parents before children;
// Kinect's SDK order does not, so code must not assume it.
#pragma once
#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace chor {

using Vec3 = std::array<double, 3>;

struct Skeleton {
  std::vector<std::string> names;
  std::vector<int> parents;        // -1 for the root
  std::vector<Vec3> rest_offsets;  // metres from the parent (the root's: its rest position); empty if unknown

  std::size_t size() const { return names.size(); }
  std::optional<std::size_t> find(std::string_view name) const;
  // Pairs (parent, child) for every joint that has a parent: the bones to draw or measure.
  std::vector<std::pair<int, int>> bones() const;
  // Trees in it: 1, or 2 for a couple.
  std::size_t dancers() const;
  // Throws std::logic_error unless names, parents and offsets agree in size
  // and the parents form one tree, or two (a couple).
  void validate() const;
  bool same_joints(const Skeleton& other) const { return names == other.names && parents == other.parents; }
};

// Joints above `j` on the way to its root.
int joint_depth(const Skeleton& s, std::size_t j);
// Whether `child` lies below `ancestor` (not itself).
bool descends(const Skeleton& s, std::size_t child, std::size_t ancestor);
// The deepest joint at or above both `a` and `b` (where two limbs meet).
std::size_t common_ancestor(const Skeleton& s, std::size_t a, std::size_t b);

// The canonical skeleton: Kinect v2's 25 joints in SDK JointType order (the
// paper's 75-value frame). No rest offsets: the sensor does not report any.
const Skeleton& kinect25_skeleton();
// A Kinect25 joint's index by its name, which must be one of them.
std::size_t kinect25_joint(std::string_view name);

}  // namespace chor
