#include "motion/limb_reach.hpp"

#include <algorithm>
#include <cmath>

#include "motion/point.hpp"

namespace chor {

using V3 = Point3;

bool reach_two_bone(float* frame, int top, int middle, int end, const std::vector<int>& below, const double target[3]) {
  const V3 root = joint_at(frame, top), joint = joint_at(frame, middle), old_end = joint_at(frame, end);
  const double upper = (joint - root).norm(), lower = (old_end - joint).norm();
  V3 goal{target[0], target[1], target[2]};
  V3 span = goal - root;
  double d = span.norm();
  if (!(d > 1e-6) || !(upper > 1e-6) || !(lower > 1e-6)) return false;
  const V3 u = span * (1 / d);
  d = std::clamp(d, std::abs(upper - lower) + 1e-6, upper + lower - 1e-6);
  goal = root + u * d;
  V3 side = (joint - root) - u * (joint - root).dot(u);
  if (!(side.norm() > 1e-9)) return false;
  side = side * (1 / side.norm());
  const double along = (upper * upper - lower * lower + d * d) / (2 * d);
  const double out = std::sqrt(std::max(0.0, upper * upper - along * along));
  put_joint(frame, middle, root + u * along + side * out);
  const V3 moved = goal - old_end;
  put_joint(frame, end, old_end + moved);
  for (int j : below) put_joint(frame, j, joint_at(frame, j) + moved);
  return true;
}

}  // namespace chor
