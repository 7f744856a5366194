// A skeleton posed: joint rotations solved from positions, and positions from
// rotations (forward kinematics). The BVH writer, the rigid projection of
// generated frames and rotation coordinates share one solver, so a frame
// means the same body wherever it goes.
#pragma once
#include <vector>

#include "motion/clip.hpp"
#include "motion/rotation.hpp"
#include "motion/skeleton.hpp"

namespace chor {

// Per joint, its children in index order.
std::vector<std::vector<int>> children_of(const Skeleton& skeleton);

// Depth-first from the root, children in index order: the order a BVH file
// lists its joints in (a skeleton read from BVH keeps its own order).
std::vector<int> depth_first_order(const Skeleton& skeleton, const std::vector<std::vector<int>>& children);

// Rest offsets in metres: the skeleton's, or (Kinect has none) the first
// frame's bones at their mean lengths over the clip. One frame, not mean
// directions: a joint's bones keep the angles between them that the clip has.
std::vector<Vec3> rest_offsets_for(const Clip& clip);

// The skeleton's rest offsets (or, without them, the first frame's bone
// directions) scaled to the clip's median bone lengths: the clip's own body
// in the skeleton's rest shape.
std::vector<Vec3> rest_offsets_at_clip_lengths(const Clip& clip);
// `rest` (a skeleton's rest offsets) with every bone scaled to `lengths` (per
// joint, metres); a zero rest offset points up.
std::vector<Vec3> rest_offsets_at_lengths(const Skeleton& skeleton, std::vector<Vec3> rest,
                                          const std::vector<double>& lengths);

// Joints that a clip keeps straight: a joint is stiff when the distance from
// its parent to each of its children varies by at most `max_spread` (std /
// median) over the clip's frames, so it does not bend (the CMU dancers' wrists,
// hands and upper spine: 0.2-2 % against 5 % and more for a knee or elbow).
// Needs `min_frames` frames to tell; fewer give no stiff joints.
constexpr double kStiffSpread = 0.035;  // eval's kRigidSpread: the rigid pairs it measures
std::vector<bool> stiff_joints(const Clip& clip, double max_spread = kStiffSpread, std::size_t min_frames = 30);
// The same over several clips of one skeleton, their frames pooled: a
// corpus's training clips tell a short prime's bent wrist from a joint that bends.
std::vector<bool> stiff_joints(const std::vector<const Clip*>& clips, double max_spread = kStiffSpread,
                               std::size_t min_frames = 30);

// World rotations and positions of a skeleton, one frame at a time, so that
// every bone points from its (solved) parent towards the frame's joint.
// Solved positions are forward kinematics of the solved rotations on the
// rest offsets: on the skeleton by construction, whatever the frame was.
// A stiff joint keeps its rest rotation relative to its parent: its parent's
// rotation is fitted to the stiff joint's children too (one rigid body).
class PoseSolver {
 public:
  PoseSolver(const Skeleton& skeleton, std::vector<Vec3> rest, std::vector<bool> stiff = {});

  const std::vector<int>& order() const { return order_; }
  const std::vector<std::vector<int>>& children() const { return children_; }
  const std::vector<Vec3>& rest() const { return rest_; }

  // Parents before children, so each joint starts from where its parent's
  // solved rotation put it: errors do not pile up down a chain.
  void solve(const float* frame);

  const Mat3& world_rotation(int joint) const { return world_[joint]; }
  Mat3 local_rotation(int joint) const;  // relative to the parent's (the root's: its world rotation)
  const Vec3& solved_position(int joint) const { return solved_[joint]; }
  // Every solved position, [joints * 3].
  void solved_frame(float* frame) const;

 private:
  Mat3 fit(int joint, const Mat3& parent_world, const float* frame);
  void add_pairs(int joint, int child, const Vec3& through, const float* frame);

  const Skeleton& skeleton_;
  std::vector<Vec3> rest_;
  std::vector<bool> stiff_;  // per joint
  std::vector<std::vector<int>> children_;
  std::vector<int> order_;
  std::vector<Mat3> world_;
  std::vector<Vec3> solved_;
  std::vector<VectorPair> pairs_;
};

// Forward kinematics: world positions [joints * 3] from each joint's rotation
// relative to its parent (`local`, the root's in world axes) and the root's
// position, on the rest offsets, visiting joints in `order` (parents first).
void forward_kinematics(const Skeleton& skeleton, const std::vector<Vec3>& rest, const std::vector<int>& order,
                        const std::vector<Mat3>& local, const Vec3& root, float* positions);

}  // namespace chor
