// What a model frame holds: the joints' world positions, a pose that cannot
// drift apart from where the dancer is, or joint rotations that cannot
// stretch the body.
//
// World: joints x 3 positions (the paper's).
// Root-relative: joints x 3; every joint but the root relative to the root;
//   the root's own slot holds its horizontal velocity (X and Z, metres per
//   frame) and its height (Y), so the floor position is integrated while the
//   pose and height stay bounded.
// Grounded: root-relative, but the root's slot holds the height of the lowest
//   foot joint instead of the root's: sampled noise in it moves the feet over
//   the floor by as much as the recorded feet leave it (a centimetre or two),
//   and the pose alone sets how high the root stands on them.
// Rotations: 4 + 6 x (joints with children) values, decoded by forward
//   kinematics on a body's rest offsets, so a decoded frame is on the skeleton
//   whatever the numbers (FrameCodec below has the layout).
#pragma once
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "motion/clip.hpp"
#include "motion/rotation.hpp"

namespace chor {

enum class Coordinates { World, RootRelative, Grounded, Rotations };
std::string to_string(Coordinates coords);
// "world", "root-relative", "grounded" or "rotations".
std::optional<Coordinates> parse_coordinates(std::string_view text);
// The names parse_coordinates accepts, for error messages.
constexpr const char* kCoordinateNames = "world, root-relative, grounded or rotations";
// Whether every joint but the root is held relative to the root and the
// root's slot holds its floor velocity (root-relative and grounded frames).
inline bool root_relative(Coordinates coords) {
  return coords == Coordinates::RootRelative || coords == Coordinates::Grounded;
}

// The skeleton's root joint.
int root_joint(const Skeleton& skeleton);

// One frame [joints * 3] of positions to world, root-relative or grounded
// coordinates. `previous_root` (3 values) is the root of the frame before, for
// the root's velocity; `feet` are the joints a grounded frame's height is the
// lowest of, foot_joints_or_all (foot_plant.hpp; grounded frames only).
void encode_frame(Coordinates coords, int root, std::size_t joints, const float* positions, const float* previous_root,
                  float* model_frame, std::span<const int> feet = {});
// The inverse: positions from a model frame and the previous frame's root.
void decode_frame(Coordinates coords, int root, std::size_t joints, const float* model_frame,
                  const float* previous_root, float* positions, std::span<const int> feet = {});

// A clip's frames in world, root-relative or grounded coordinates [frames, joints * 3].
// The first frame's root velocity is the second's (a clip has no frame before it).
std::vector<float> encode_clip(Coordinates coords, const Clip& clip);

// Where a stream of frames stands after its latest frame: what decoding the
// next one integrates from.
struct StreamState {
  Vec3 root{0, 0, 0};  // the root's position, metres
  double heading = 0;  // rotations: the root's yaw (FrameCodec), radians in (-pi, pi]
};

// Model frames of one skeleton in one kind of coordinates, both ways.
//
// A rotation frame is, in order:
//   [0] [1] [2]  the root's velocity X, its height Y, its velocity Z: the
//                velocity in metres per frame from the frame before, in the
//                root's own heading frame (turned by -yaw), so walking
//                forward reads the same whichever way the dancer faces;
//   [3]          the heading rate: yaw change from the frame before, radians,
//                wrapped to (-pi, pi];
//   [4..9]       the root's rotation with the heading taken out (R_root =
//                R_y(yaw) R_tilt), 6D (rotation_to_6d);
//   then 6 a joint for every other joint that has children, in index order:
//                its rotation relative to its parent's, 6D.
// Leaves carry nothing: their position is their parent's rotation applied to
// their rest offset. The yaw is the heading of the root's rest +Z axis (the
// skeleton's forward, for a body whose left is +X), rotated and projected on
// the floor: yaw = atan2(f_x, f_z) of f = R_root e_z. A clip's first frame
// moves and turns as its second (it has no frame before it).
class FrameCodec {
 public:
  // Throws InputError(where, 0, "skeleton...") when rotation coordinates
  // cannot be used on the skeleton: not a tree, or no rest offsets (the
  // zero rotation of every joint is its rest direction).
  FrameCodec(Coordinates coords, const Skeleton& skeleton, const std::string& where = "skeleton");

  Coordinates coords() const { return coords_; }
  const Skeleton& skeleton() const { return skeleton_; }
  int width() const { return width_; }  // values in a model frame
  int root() const { return root_; }

  // The body a clip is encoded on, and decoded on when a stream continues it:
  // the skeleton's rest directions at the clip's median bone lengths
  // (rotations only; empty otherwise). InputError naming `where` and the bone
  // when a bone's median length is under 1 mm: its parent's rotation could
  // not be solved from it.
  std::vector<Vec3> body_of(const Clip& clip, const std::string& where) const;

  // The clip's frames as model frames [frames, width]; rotations are solved on
  // body_of(clip) (PoseSolver, as the BVH writer solves them).
  std::vector<float> encode_clip(const Clip& clip) const;
  // The state after the clip's last frame, for a stream that continues it
  // (`body`: body_of(clip) for rotations, ignored otherwise).
  StreamState last_state(const Clip& clip, const std::vector<Vec3>& body) const;

  // One model frame to positions [joints * 3]: the root's position and
  // heading integrated from `state`, which then moves on to this frame's.
  // Rotations: forward kinematics on `body`, so bone lengths and the
  // distances between siblings (hips, shoulders) are the body's, to float
  // rounding. Allocates nothing after a thread's first call.
  void decode(const float* model_frame, const std::vector<Vec3>& body, StreamState& state, float* positions) const;
  // Positions back to a world, root-relative or grounded model frame, from the state
  // before them; the state moves on to them. Rotation frames are not
  // re-encoded one at a time: nothing needs to (decoded frames are already on
  // the skeleton), and a clip is encoded whole (encode_clip).
  void encode(const float* positions, StreamState& state, float* model_frame) const;

 private:
  std::vector<float> encode_rotations(const Clip& clip) const;

  Coordinates coords_;
  Skeleton skeleton_;
  int root_ = 0, width_ = 0;
  std::vector<int> feet_;   // grounded: foot_joints_or_all
  std::vector<int> order_;  // parents first (depth first from the root)
  std::vector<int> slot_;   // per joint: where its 6D starts in a rotation frame, or -1 (a leaf)
};

}  // namespace chor
