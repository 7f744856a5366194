// 3x3 rotations for the BVH reader and writer and rotation coordinates:
// products, axis rotations, Euler angles in any of the six Tait-Bryan orders,
// the rotations that point a skeleton's bones where given positions say, and
// the continuous 6D form a network reads and predicts.
#pragma once
#include <array>
#include <vector>

#include "motion/skeleton.hpp"

namespace chor {

using Mat3 = std::array<double, 9>;  // row-major; acts on column vectors

constexpr Mat3 kIdentity3 = {1, 0, 0, 0, 1, 0, 0, 0, 1};

Mat3 multiply(const Mat3& a, const Mat3& b);
Mat3 transpose(const Mat3& m);
Vec3 rotate(const Mat3& m, const Vec3& v);

// A rotation by `radians` about axis 0 (X), 1 (Y) or 2 (Z).
Mat3 axis_rotation(int axis, double radians);

// Angles (radians) with R = R_order[0](a0) R_order[1](a1) R_order[2](a2), the
// BVH convention for channels listed in `order` (three distinct axes).
// Middle angle in [-pi/2, pi/2]; at gimbal lock the last angle is 0.
std::array<double, 3> euler_angles(const Mat3& r, const std::array<int, 3>& order);

// The same rotation as `angles`, expressed with each angle as near as possible
// to `previous` (the other Euler solution, and multiples of 2 pi), so that
// curves in animation tools do not jump by 360 degrees.
std::array<double, 3> nearest_euler(const std::array<double, 3>& angles, const std::array<double, 3>& previous);

// The smallest rotation taking direction `from` to direction `to` (both nonzero).
Mat3 rotation_between(const Vec3& from, const Vec3& to);

// The rotation R minimizing sum_i w_i |R a_i - b_i|^2 (Horn's quaternion
// method). `prior` breaks ties: it is pulled towards with a weight of 1e-6 of
// the pairs', which decides the twist when all a_i are collinear.
struct VectorPair {
  Vec3 a, b;
  double weight = 1;
};
Mat3 best_fit_rotation(const std::vector<VectorPair>& pairs, const Mat3& prior);

// The continuous 6D form of a rotation (Zhou et al. 2019, "On the Continuity
// of Rotation Representations in Neural Networks"): its first two columns,
// (r00, r10, r20, r01, r11, r21). Unlike Euler angles or quaternions it has no
// jumps a network would have to learn across.
void rotation_to_6d(const Mat3& r, float* six);
// Back by Gram-Schmidt: the first column normalized, the second made
// orthogonal to it and normalized, the third their cross product. Any six
// numbers give a rotation (det +1); a zero or collinear pair falls back to a
// nearby axis, so a network's sample never decodes to a non-rotation.
Mat3 rotation_from_6d(const float* six);

}  // namespace chor
