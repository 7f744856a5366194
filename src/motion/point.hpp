// A point in space for the geometry of a frame's joints ([joints * 3] floats,
// metres): limb reach (motion/limb_reach), partners' contact
// (generate/partner_contact) and reading a rig's rest pose (motion/rig_reading)
// do their sums in double with it.
#pragma once
#include <cmath>

namespace chor {

struct Point3 {
  double x, y, z;
  Point3 operator+(Point3 o) const { return {x + o.x, y + o.y, z + o.z}; }
  Point3 operator-(Point3 o) const { return {x - o.x, y - o.y, z - o.z}; }
  Point3 operator*(double s) const { return {x * s, y * s, z * s}; }
  double dot(Point3 o) const { return x * o.x + y * o.y + z * o.z; }
  double norm() const { return std::sqrt(dot(*this)); }
  Point3 cross(Point3 o) const { return {y * o.z - z * o.y, z * o.x - x * o.z, x * o.y - y * o.x}; }
};

inline Point3 joint_at(const float* frame, int j) { return {frame[3 * j], frame[3 * j + 1], frame[3 * j + 2]}; }
inline void put_joint(float* frame, int j, Point3 p) {
  frame[3 * j] = static_cast<float>(p.x), frame[3 * j + 1] = static_cast<float>(p.y);
  frame[3 * j + 2] = static_cast<float>(p.z);
}

}  // namespace chor
