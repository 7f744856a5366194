#include "motion/rotation.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace chor {

namespace {

constexpr double kPi = std::numbers::pi;

double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double norm(const Vec3& a) { return std::sqrt(dot(a, a)); }
Vec3 scaled(const Vec3& a, double s) { return {a[0] * s, a[1] * s, a[2] * s}; }

// Rodrigues: a rotation by `angle` about the unit vector `axis`.
Mat3 axis_angle(const Vec3& axis, double angle) {
  const double c = std::cos(angle), s = std::sin(angle), t = 1 - c;
  const double x = axis[0], y = axis[1], z = axis[2];
  return {t * x * x + c,     t * x * y - s * z, t * x * z + s * y,  //
          t * x * y + s * z, t * y * y + c,     t * y * z - s * x,  //
          t * x * z - s * y, t * y * z + s * x, t * z * z + c};
}

Mat3 from_quaternion(double w, double x, double y, double z) {
  return {1 - 2 * (y * y + z * z), 2 * (x * y - w * z),     2 * (x * z + w * y),  //
          2 * (x * y + w * z),     1 - 2 * (x * x + z * z), 2 * (y * z - w * x),  //
          2 * (x * z - w * y),     2 * (y * z + w * x),     1 - 2 * (x * x + y * y)};
}

using Mat4 = std::array<std::array<double, 4>, 4>;

// The eigenvector of the largest eigenvalue of a symmetric 4x4 matrix, by
// cyclic Jacobi rotations (exact to rounding for so small a matrix).
std::array<double, 4> top_eigenvector(Mat4 a) {
  Mat4 v{};
  for (int i = 0; i < 4; ++i) v[i][i] = 1;
  for (int sweep = 0; sweep < 50; ++sweep) {
    double off = 0;
    for (int p = 0; p < 4; ++p)
      for (int q = p + 1; q < 4; ++q) off += a[p][q] * a[p][q];
    if (off < 1e-30) break;
    for (int p = 0; p < 4; ++p)
      for (int q = p + 1; q < 4; ++q) {
        if (a[p][q] == 0) continue;
        const double theta = (a[q][q] - a[p][p]) / (2 * a[p][q]);
        const double t = (theta >= 0 ? 1 : -1) / (std::abs(theta) + std::sqrt(theta * theta + 1));
        const double c = 1 / std::sqrt(t * t + 1), s = t * c;
        for (int k = 0; k < 4; ++k) {  // a <- a J
          const double akp = a[k][p], akq = a[k][q];
          a[k][p] = c * akp - s * akq;
          a[k][q] = s * akp + c * akq;
        }
        for (int k = 0; k < 4; ++k) {  // a <- J^T a
          const double apk = a[p][k], aqk = a[q][k];
          a[p][k] = c * apk - s * aqk;
          a[q][k] = s * apk + c * aqk;
        }
        for (int k = 0; k < 4; ++k) {
          const double vkp = v[k][p], vkq = v[k][q];
          v[k][p] = c * vkp - s * vkq;
          v[k][q] = s * vkp + c * vkq;
        }
      }
  }
  int best = 0;
  for (int i = 1; i < 4; ++i)
    if (a[i][i] > a[best][best]) best = i;
  return {v[0][best], v[1][best], v[2][best], v[3][best]};
}

double wrap_near(double angle, double target) {
  return angle + 2 * kPi * std::round((target - angle) / (2 * kPi));
}

}  // namespace

Mat3 multiply(const Mat3& a, const Mat3& b) {
  Mat3 c{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) c[i * 3 + j] = a[i * 3] * b[j] + a[i * 3 + 1] * b[3 + j] + a[i * 3 + 2] * b[6 + j];
  return c;
}

Mat3 transpose(const Mat3& m) { return {m[0], m[3], m[6], m[1], m[4], m[7], m[2], m[5], m[8]}; }

Vec3 rotate(const Mat3& m, const Vec3& v) {
  return {m[0] * v[0] + m[1] * v[1] + m[2] * v[2], m[3] * v[0] + m[4] * v[1] + m[5] * v[2],
          m[6] * v[0] + m[7] * v[1] + m[8] * v[2]};
}

Mat3 axis_rotation(int axis, double radians) {
  const double c = std::cos(radians), s = std::sin(radians);
  switch (axis) {
    case 0: return {1, 0, 0, 0, c, -s, 0, s, c};
    case 1: return {c, 0, s, 0, 1, 0, -s, 0, c};
    default: return {c, -s, 0, s, c, 0, 0, 0, 1};
  }
}

std::array<double, 3> euler_angles(const Mat3& r, const std::array<int, 3>& order) {
  const int i = order[0], j = order[1], k = order[2];
  auto at = [&](int row, int col) { return r[row * 3 + col]; };
  // +1 for the cyclic orders (XYZ, YZX, ZXY), -1 for the others.
  const double s = (j - i + 3) % 3 == 1 ? 1.0 : -1.0;
  const double middle = std::asin(std::clamp(s * at(i, k), -1.0, 1.0));
  if (std::cos(middle) > 1e-9)
    return {std::atan2(-s * at(j, k), at(k, k)), middle, std::atan2(-s * at(i, j), at(i, i))};
  // Gimbal lock: only a0 +- a2 is defined; take a2 = 0 and read a0 off R R_j(middle)^T = R_i(a0).
  const Mat3 first = multiply(r, transpose(axis_rotation(j, middle)));
  const int next = (i + 1) % 3, after = (i + 2) % 3;
  return {std::atan2(first[after * 3 + next], first[next * 3 + next]), middle, 0.0};
}

std::array<double, 3> nearest_euler(const std::array<double, 3>& a, const std::array<double, 3>& previous) {
  // Every Tait-Bryan rotation has a second solution (a0 + pi, pi - a1, a2 + pi).
  const std::array<std::array<double, 3>, 2> candidates = {a, std::array<double, 3>{a[0] + kPi, kPi - a[1], a[2] + kPi}};
  std::array<double, 3> best{};
  double best_distance = INFINITY;
  for (const auto& c : candidates) {
    std::array<double, 3> near{};
    double distance = 0;
    for (int k = 0; k < 3; ++k) {
      near[k] = wrap_near(c[k], previous[k]);
      distance += std::abs(near[k] - previous[k]);
    }
    if (distance < best_distance) {
      best_distance = distance;
      best = near;
    }
  }
  return best;
}

Mat3 rotation_between(const Vec3& from, const Vec3& to) {
  const Vec3 u = scaled(from, 1 / norm(from)), v = scaled(to, 1 / norm(to));
  const Vec3 axis = cross(u, v);
  const double sin_angle = norm(axis), cos_angle = dot(u, v);
  if (sin_angle > 1e-12) return axis_angle(scaled(axis, 1 / sin_angle), std::atan2(sin_angle, cos_angle));
  if (cos_angle > 0) return kIdentity3;
  // Opposite directions: half a turn about any axis perpendicular to u.
  const Vec3 helper = std::abs(u[0]) < 0.9 ? Vec3{1, 0, 0} : Vec3{0, 1, 0};
  const Vec3 perpendicular = cross(u, helper);
  return axis_angle(scaled(perpendicular, 1 / norm(perpendicular)), kPi);
}

Mat3 best_fit_rotation(const std::vector<VectorPair>& pairs, const Mat3& prior) {
  // S = sum w a b^T, with the prior's axes as three faint extra pairs.
  std::array<std::array<double, 3>, 3> s{};
  double total = 0;
  for (const VectorPair& p : pairs) {
    total += p.weight;
    for (int x = 0; x < 3; ++x)
      for (int y = 0; y < 3; ++y) s[x][y] += p.weight * p.a[x] * p.b[y];
  }
  const double faint = 1e-6 * (total > 0 ? total : 1);
  for (int x = 0; x < 3; ++x)
    for (int y = 0; y < 3; ++y) s[x][y] += faint * prior[y * 3 + x];  // a = e_x, b = prior e_x
  const Mat4 n = {{{s[0][0] + s[1][1] + s[2][2], s[1][2] - s[2][1], s[2][0] - s[0][2], s[0][1] - s[1][0]},
                   {s[1][2] - s[2][1], s[0][0] - s[1][1] - s[2][2], s[0][1] + s[1][0], s[2][0] + s[0][2]},
                   {s[2][0] - s[0][2], s[0][1] + s[1][0], -s[0][0] + s[1][1] - s[2][2], s[1][2] + s[2][1]},
                   {s[0][1] - s[1][0], s[2][0] + s[0][2], s[1][2] + s[2][1], -s[0][0] - s[1][1] + s[2][2]}}};
  const std::array<double, 4> q = top_eigenvector(n);
  const double length = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  return from_quaternion(q[0] / length, q[1] / length, q[2] / length, q[3] / length);
}

void rotation_to_6d(const Mat3& r, float* six) {
  for (int row = 0; row < 3; ++row) {
    six[row] = static_cast<float>(r[row * 3]);
    six[3 + row] = static_cast<float>(r[row * 3 + 1]);
  }
}

Mat3 rotation_from_6d(const float* six) {
  // Below this length a column points nowhere: a sample that collapsed.
  constexpr double kTiny = 1e-12;
  Vec3 a = {six[0], six[1], six[2]}, b = {six[3], six[4], six[5]};
  const double la = norm(a);
  a = la > kTiny ? scaled(a, 1 / la) : Vec3{1, 0, 0};
  const double along = dot(a, b);
  b = {b[0] - along * a[0], b[1] - along * a[1], b[2] - along * a[2]};
  double lb = norm(b);
  if (!(lb > kTiny)) {  // collinear with the first column: any perpendicular will do
    b = cross(a, std::abs(a[0]) < 0.9 ? Vec3{1, 0, 0} : Vec3{0, 1, 0});
    lb = norm(b);
  }
  b = scaled(b, 1 / lb);
  const Vec3 c = cross(a, b);
  return {a[0], b[0], c[0], a[1], b[1], c[1], a[2], b[2], c[2]};
}

}  // namespace chor
