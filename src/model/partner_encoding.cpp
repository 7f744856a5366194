#include "model/partner_encoding.hpp"

#include <algorithm>
#include <cmath>

#include "common/errors.hpp"

namespace chor::model {

std::optional<std::pair<int, int>> hip_joints(const Skeleton& body) {
  for (auto [l, r] : {std::pair{"HipLeft", "HipRight"}, {"lThigh", "rThigh"}, {"LeftUpLeg", "RightUpLeg"}}) {
    const auto left = body.find(l), right = body.find(r);
    if (left && right) return std::pair{static_cast<int>(*left), static_cast<int>(*right)};
  }
  return std::nullopt;
}

Viewpoint viewpoint_of(const Skeleton& body, const std::string& where) {
  const auto hips = hip_joints(body);
  if (!hips)
    throw InputError(where, 0, "skeleton",
                     "a partner model sees its leader from its hips: it needs HipLeft and HipRight (or lThigh and "
                     "rThigh, LeftUpLeg and RightUpLeg)");
  return {body.size(), root_joint(body), hips->first, hips->second};
}

void leader_as_seen(const Viewpoint& view, const float* leader, const float* follower, float* out) {
  const float* root = follower + 3 * view.root;
  const float* l = follower + 3 * view.hip_left;
  const float* r = follower + 3 * view.hip_right;
  double lx = l[0] - r[0], lz = l[2] - r[2];
  const double n = std::hypot(lx, lz);
  if (n > 1e-6) lx /= n, lz /= n;
  else lx = 1, lz = 0;
  for (std::size_t j = 0; j < view.joints; ++j) {
    const double dx = leader[3 * j] - root[0], dz = leader[3 * j + 2] - root[2];
    out[3 * j + 0] = static_cast<float>(dx * lx + dz * lz);   // to the follower's left
    out[3 * j + 1] = leader[3 * j + 1];
    out[3 * j + 2] = static_cast<float>(-dx * lz + dz * lx);  // ahead of it
  }
}

void with_leader_step(int root_index, const Clip& leader, std::size_t t, float sign, float* model_frame) {
  if (leader.frames() < 2) return;  // a leader standing still
  const std::size_t now = std::min(std::max<std::size_t>(t, 1), leader.frames() - 1);
  const int r = root_joint(leader.skeleton);
  const float *a = leader.frame(now) + 3 * r, *b = leader.frame(now - 1) + 3 * r;
  model_frame[3 * root_index] += sign * (a[0] - b[0]);
  model_frame[3 * root_index + 2] += sign * (a[2] - b[2]);
}

const float* anchor_of(const Clip& leader, std::size_t t, bool leader_zeroed) {
  return leader.frame(leader_zeroed ? 0 : t) + 3 * root_joint(leader.skeleton);
}

int own_width(const FrameCodec& codec, bool root_from_leader) {
  return codec.width() + (root_from_leader ? kOffsetValues : 0);
}

void floor_offset(const float* root, const float* anchor, float* offset) {
  offset[0] = root[0] - anchor[0];
  offset[1] = root[2] - anchor[2];
}

void pull_to_offset(int root_index, const Vec3& previous_root, const float* anchor, const float* offset,
                    float* model_frame) {
  float* v = model_frame + 3 * root_index;
  for (int axis : {0, 2}) {
    const double to_offset = anchor[axis] + offset[axis / 2] - previous_root[axis];
    v[axis] = static_cast<float>((1 - kLeaderPull) * v[axis] + kLeaderPull * to_offset);
  }
}

bool pull_within_reach(int root_index, const Vec3& previous_root, const float* anchor, double reach,
                       float* model_frame) {
  float* v = model_frame + 3 * root_index;
  const double dx = previous_root[0] + v[0] - anchor[0], dz = previous_root[2] + v[2] - anchor[2];
  const double apart = std::hypot(dx, dz);
  if (!(apart > reach)) return false;
  const double back = kReachPull * (apart - reach) / apart;
  v[0] -= static_cast<float>(back * dx);
  v[2] -= static_cast<float>(back * dz);
  return true;
}

}  // namespace chor::model
