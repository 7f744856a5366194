#include "motion/coordinates.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

#include <fmt/format.h>

#include "common/errors.hpp"
#include "motion/bones.hpp"
#include "motion/foot_plant.hpp"
#include "motion/pose.hpp"

namespace chor {

namespace {

constexpr double kPi = std::numbers::pi;
// A bone shorter than this (metres) cannot say which way its parent turns.
constexpr double kMinBone = 1e-3;
// Rotation frames: the root's motion (vx, y, vz, heading rate), then its 6D tilt.
constexpr int kRootMotion = 4, kSix = 6;

// An angle in (-pi, pi].
double wrap_angle(double a) {
  const double w = std::remainder(a, 2 * kPi);
  return w <= -kPi ? w + 2 * kPi : w;
}

// The heading of the rest +Z axis after the rotation, on the floor.
double yaw_of(const Mat3& r) { return std::atan2(r[2], r[8]); }

}  // namespace

std::string to_string(Coordinates coords) {
  switch (coords) {
    case Coordinates::World: return "world";
    case Coordinates::RootRelative: return "root-relative";
    case Coordinates::Grounded: return "grounded";
    case Coordinates::Rotations: return "rotations";
  }
  throw std::logic_error("to_string: unknown Coordinates");
}

std::optional<Coordinates> parse_coordinates(std::string_view text) {
  if (text == "world") return Coordinates::World;
  if (text == "root-relative") return Coordinates::RootRelative;
  if (text == "grounded") return Coordinates::Grounded;
  if (text == "rotations") return Coordinates::Rotations;
  return std::nullopt;
}

int root_joint(const Skeleton& skeleton) {
  for (std::size_t j = 0; j < skeleton.size(); ++j)
    if (skeleton.parents[j] < 0) return static_cast<int>(j);
  throw std::logic_error("root_joint: the skeleton has no root");
}

namespace {

// The lowest of the feet's heights in a frame of values a joint: world
// positions (the root's own slot counted as offset 0 in a model frame).
float lowest_height(const float* values, int root, bool relative, std::span<const int> feet) {
  if (feet.empty()) throw std::logic_error("grounded coordinates: no joints to stand on");
  float low = std::numeric_limits<float>::infinity();
  for (int j : feet) low = std::min(low, relative && j == root ? 0.f : values[3 * j + 1]);
  return low;
}

}  // namespace

void encode_frame(Coordinates coords, int root, std::size_t joints, const float* p, const float* previous_root,
                  float* f, std::span<const int> feet) {
  if (coords == Coordinates::World) {
    std::copy(p, p + joints * 3, f);
    return;
  }
  const float* r = p + 3 * root;
  for (std::size_t j = 0; j < joints; ++j)
    if (static_cast<int>(j) != root)
      for (int a = 0; a < 3; ++a) f[3 * j + a] = p[3 * j + a] - r[a];
  float* slot = f + 3 * root;
  slot[0] = r[0] - previous_root[0];
  slot[1] = coords == Coordinates::Grounded ? lowest_height(p, root, false, feet) : r[1];
  slot[2] = r[2] - previous_root[2];
}

void decode_frame(Coordinates coords, int root, std::size_t joints, const float* f, const float* previous_root,
                  float* p, std::span<const int> feet) {
  if (coords == Coordinates::World) {
    std::copy(f, f + joints * 3, p);
    return;
  }
  const float* slot = f + 3 * root;
  // Grounded: the root stands as high above the lowest foot as the pose holds it.
  const float height = coords == Coordinates::Grounded ? slot[1] - lowest_height(f, root, true, feet) : slot[1];
  const float r[3] = {previous_root[0] + slot[0], height, previous_root[2] + slot[2]};
  for (std::size_t j = 0; j < joints; ++j)
    for (int a = 0; a < 3; ++a) p[3 * j + a] = static_cast<int>(j) == root ? r[a] : r[a] + f[3 * j + a];
}

std::vector<float> encode_clip(Coordinates coords, const Clip& clip) {
  if (coords == Coordinates::Rotations) throw std::logic_error("encode_clip: rotation frames need a FrameCodec");
  const std::size_t joints = clip.joints(), frames = clip.frames(), values = joints * 3;
  std::vector<float> out(clip.positions.size());
  if (frames == 0) return out;
  const int root = root_joint(clip.skeleton);
  const std::vector<int> feet = coords == Coordinates::Grounded ? foot_joints_or_all(clip.skeleton) : std::vector<int>{};
  float before[3];
  const float* r0 = clip.frame(0) + 3 * root;
  const float* r1 = clip.frame(frames > 1 ? 1 : 0) + 3 * root;
  for (int a = 0; a < 3; ++a) before[a] = 2 * r0[a] - r1[a];  // frame 0 moves as frame 1 does
  for (std::size_t t = 0; t < frames; ++t) {
    encode_frame(coords, root, joints, clip.frame(t), t == 0 ? before : clip.frame(t - 1) + 3 * root,
                 out.data() + t * values, feet);
  }
  return out;
}

// ---------------------------------------------------------------- FrameCodec

FrameCodec::FrameCodec(Coordinates coords, const Skeleton& skeleton, const std::string& where)
    : coords_(coords), skeleton_(skeleton), width_(static_cast<int>(skeleton.size() * 3)) {
  if (coords_ != Coordinates::Rotations) {
    root_ = skeleton_.size() ? root_joint(skeleton_) : 0;
    if (coords_ == Coordinates::Grounded) feet_ = foot_joints_or_all(skeleton_);
    return;
  }
  try {
    skeleton_.validate();
  } catch (const std::logic_error& e) {
    throw InputError(where, 0, "skeleton.parents", fmt::format("rotation coordinates need a tree: {}", e.what()));
  }
  if (skeleton_.dancers() != 1)
    throw InputError(where, 0, "skeleton.parents", "rotation coordinates are one dancer's: this skeleton is a couple");
  if (skeleton_.rest_offsets.empty())
    throw InputError(where, 0, "skeleton.rest_offsets",
                     "none: rotation coordinates turn every joint from its rest direction (import BVH, which has "
                     "them; Kinect recordings have none)");
  root_ = root_joint(skeleton_);
  const std::vector<std::vector<int>> children = children_of(skeleton_);
  order_ = depth_first_order(skeleton_, children);
  slot_.assign(skeleton_.size(), -1);
  width_ = kRootMotion;
  slot_[root_] = width_;
  width_ += kSix;
  for (std::size_t j = 0; j < skeleton_.size(); ++j)
    if (static_cast<int>(j) != root_ && !children[j].empty()) {
      slot_[j] = width_;
      width_ += kSix;
    }
}

std::vector<Vec3> FrameCodec::body_of(const Clip& clip, const std::string& where) const {
  if (coords_ != Coordinates::Rotations) return {};
  const std::vector<double> lengths = median_bone_lengths(clip);
  for (std::size_t j = 0; j < lengths.size(); ++j)
    if (skeleton_.parents[j] >= 0 && !(lengths[j] >= kMinBone))
      throw InputError(where, 0, fmt::format("bone {}-{}", skeleton_.names[skeleton_.parents[j]], skeleton_.names[j]),
                       fmt::format("has a median length of {:.3g} mm: rotation coordinates need every bone at least "
                                   "{:g} mm long, to solve which way its joint turns",
                                   lengths[j] * 1000, kMinBone * 1000));
  return rest_offsets_at_lengths(skeleton_, skeleton_.rest_offsets, lengths);
}

std::vector<float> FrameCodec::encode_clip(const Clip& clip) const {
  if (coords_ != Coordinates::Rotations) return chor::encode_clip(coords_, clip);
  return encode_rotations(clip);
}

std::vector<float> FrameCodec::encode_rotations(const Clip& clip) const {
  const std::size_t frames = clip.frames(), w = static_cast<std::size_t>(width_);
  std::vector<float> out(frames * w);
  if (frames == 0) return out;
  PoseSolver solver(skeleton_, body_of(clip, clip.source.path.empty() ? clip.name : clip.source.path));
  std::vector<Vec3> roots(frames);
  std::vector<double> yaws(frames);
  for (std::size_t t = 0; t < frames; ++t) {
    solver.solve(clip.frame(t));
    float* f = out.data() + t * w;
    const Mat3& r = solver.world_rotation(root_);
    yaws[t] = yaw_of(r);
    roots[t] = solver.solved_position(root_);
    rotation_to_6d(multiply(axis_rotation(1, -yaws[t]), r), f + slot_[root_]);
    for (std::size_t j = 0; j < skeleton_.size(); ++j)
      if (static_cast<int>(j) != root_ && slot_[j] >= 0) rotation_to_6d(solver.local_rotation(static_cast<int>(j)), f + slot_[j]);
  }
  for (std::size_t t = 0; t < frames; ++t) {
    const std::size_t from = t == 0 ? std::min<std::size_t>(1, frames - 1) : t;  // frame 0 moves as frame 1
    float* f = out.data() + t * w;
    if (from == 0) {
      f[0] = f[2] = f[3] = 0;  // one frame: standing still
    } else {
      const Vec3 step = {roots[from][0] - roots[from - 1][0], 0, roots[from][2] - roots[from - 1][2]};
      const Vec3 local = rotate(axis_rotation(1, -yaws[from]), step);
      f[0] = static_cast<float>(local[0]);
      f[2] = static_cast<float>(local[2]);
      f[3] = static_cast<float>(wrap_angle(yaws[from] - yaws[from - 1]));
    }
    f[1] = static_cast<float>(roots[t][1]);
  }
  return out;
}

StreamState FrameCodec::last_state(const Clip& clip, const std::vector<Vec3>& body) const {
  if (clip.frames() == 0) throw std::logic_error("FrameCodec::last_state: an empty clip");
  const float* last = clip.frame(clip.frames() - 1);
  StreamState s{{last[3 * root_], last[3 * root_ + 1], last[3 * root_ + 2]}, 0};
  if (coords_ == Coordinates::Rotations) {
    PoseSolver solver(skeleton_, body);
    solver.solve(last);
    s.heading = yaw_of(solver.world_rotation(root_));
  }
  return s;
}

void FrameCodec::decode(const float* f, const std::vector<Vec3>& body, StreamState& state, float* positions) const {
  if (coords_ != Coordinates::Rotations) {
    const float before[3] = {static_cast<float>(state.root[0]), static_cast<float>(state.root[1]),
                             static_cast<float>(state.root[2])};
    decode_frame(coords_, root_, skeleton_.size(), f, before, positions, feet_);
    state.root = {positions[3 * root_], positions[3 * root_ + 1], positions[3 * root_ + 2]};
    return;
  }
  thread_local std::vector<Mat3> local;
  local.assign(skeleton_.size(), kIdentity3);  // leaves turn with their parents
  const double yaw = wrap_angle(state.heading + f[3]);
  const Mat3 heading = axis_rotation(1, yaw);
  for (std::size_t j = 0; j < skeleton_.size(); ++j)
    if (slot_[j] >= 0) local[j] = rotation_from_6d(f + slot_[j]);
  local[root_] = multiply(heading, local[root_]);
  const Vec3 step = rotate(heading, {f[0], 0, f[2]});
  const Vec3 root = {state.root[0] + step[0], f[1], state.root[2] + step[2]};
  forward_kinematics(skeleton_, body, order_, local, root, positions);
  state = {root, yaw};
}

void FrameCodec::encode(const float* positions, StreamState& state, float* model_frame) const {
  if (coords_ == Coordinates::Rotations)
    throw std::logic_error("FrameCodec::encode: rotation frames are encoded a clip at a time");
  const float before[3] = {static_cast<float>(state.root[0]), static_cast<float>(state.root[1]),
                           static_cast<float>(state.root[2])};
  encode_frame(coords_, root_, skeleton_.size(), positions, before, model_frame, feet_);
  state.root = {positions[3 * root_], positions[3 * root_ + 1], positions[3 * root_ + 2]};
}

}  // namespace chor
