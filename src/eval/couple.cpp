#include "eval/couple.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include <fmt/format.h>

#include "common/errors.hpp"
#include "eval/metrics.hpp"

namespace chor::eval {

namespace {

struct P3 {
  double x, y, z;
};

P3 at(const Clip& c, std::size_t t, std::size_t j) {
  const float* f = c.frame(t) + j * 3;
  return {f[0], f[1], f[2]};
}

double distance(const P3& a, const P3& b) { return std::hypot(a.x - b.x, a.y - b.y, a.z - b.z); }

// Distance from p to the segment [a, b].
double to_segment(const P3& p, const P3& a, const P3& b) {
  const P3 ab{b.x - a.x, b.y - a.y, b.z - a.z}, ap{p.x - a.x, p.y - a.y, p.z - a.z};
  const double len2 = ab.x * ab.x + ab.y * ab.y + ab.z * ab.z;
  const double s = len2 > 0 ? std::clamp((ap.x * ab.x + ap.y * ab.y + ap.z * ab.z) / len2, 0.0, 1.0) : 0.0;
  return distance(p, {a.x + s * ab.x, a.y + s * ab.y, a.z + s * ab.z});
}

std::size_t joint(const Skeleton& s, const char* name) { return *s.find(name); }

// The limb joints that can pass through a partner's torso.
std::vector<std::size_t> limb_joints(const Skeleton& s) {
  std::vector<std::size_t> out;
  for (const char* side : {"Left", "Right"})
    for (const char* part : {"Elbow", "Wrist", "Hand", "Knee", "Ankle", "Foot"})
      out.push_back(joint(s, (std::string(part) + side).c_str()));
  return out;
}

// A limb joint of `limbs`' owner inside `torso`'s torso capsule in frame t.
bool limb_in_torso(const Clip& limbs, const Clip& torso, std::size_t t, const std::vector<std::size_t>& joints) {
  static const std::size_t spine_base = joint(kinect25_skeleton(), "SpineBase"),
                           spine_top = joint(kinect25_skeleton(), "SpineShoulder");
  const P3 base = at(torso, t, spine_base), top = at(torso, t, spine_top);
  return std::any_of(joints.begin(), joints.end(),
                     [&](std::size_t j) { return to_segment(at(limbs, t, j), base, top) < kTorsoRadius; });
}

// The closest distance in frame t between joints `of_a` of a and `of_b` of b (all joints where empty).
double closest_joint(const Clip& a, const Clip& b, std::size_t t, const std::vector<std::size_t>& of_a = {},
                     const std::vector<std::size_t>& of_b = {}) {
  double best = std::numeric_limits<double>::max();
  const auto each = [](const std::vector<std::size_t>& some, std::size_t all, auto visit) {
    if (some.empty())
      for (std::size_t j = 0; j < all; ++j) visit(j);
    for (std::size_t j : some) visit(j);
  };
  each(of_a, a.joints(), [&](std::size_t i) {
    each(of_b, b.joints(), [&](std::size_t j) { best = std::min(best, point_distance(a.frame(t) + i * 3, b.frame(t) + j * 3)); });
  });
  return best;
}

std::vector<std::size_t> hand_joints(const Skeleton& s) {
  std::vector<std::size_t> out;
  for (const char* name : kHandJoints) out.push_back(joint(s, name));
  return out;
}

double correlation(const std::vector<double>& x, const std::vector<double>& y) {
  const double mx = mean_value(x), my = mean_value(y);
  double sxy = 0, sxx = 0, syy = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sxy += (x[i] - mx) * (y[i] - my), sxx += (x[i] - mx) * (x[i] - mx), syy += (y[i] - my) * (y[i] - my);
  }
  return sxx > 0 && syy > 0 ? sxy / std::sqrt(sxx * syy) : 0.0;
}

void check_couple(const Clip& a, const Clip& b, const std::string& what) {
  if (!a.skeleton.same_joints(kinect25_skeleton()) || !b.skeleton.same_joints(kinect25_skeleton()))
    throw InputError(what, 0, "skeleton", "a couple's figures need both dancers on kinect25");
  if (std::abs(a.fps - b.fps) > 1e-6)
    throw InputError(what, 0, "fps", fmt::format("the dancers are at {:g} and {:g} fps", a.fps, b.fps));
  if (std::min(a.frames(), b.frames()) < 3)
    throw InputError(what, 0, "frames", "a couple's figures need at least 3 frames of both dancers");
}

}  // namespace

CoupleStats couple_stats(const Clip& a, const Clip& b, const std::string& what) {
  check_couple(a, b, what);
  const std::size_t n = std::min(a.frames(), b.frames()), root = joint(a.skeleton, "SpineBase");
  const std::vector<std::size_t> limbs = limb_joints(a.skeleton);
  // Travel over half a second, not frame to frame, where each root's own sway dominates.
  const std::size_t step = std::min(n - 1, window_frames(a.fps, kTravelSeconds));
  const std::vector<std::size_t> hands = hand_joints(a.skeleton);
  std::vector<double> apart, closest, held, va, vb;
  std::size_t through = 0;
  for (std::size_t t = 0; t < n; ++t) {
    const P3 ra = at(a, t, root), rb = at(b, t, root);
    apart.push_back(std::hypot(ra.x - rb.x, ra.z - rb.z));
    closest.push_back(closest_joint(a, b, t));
    held.push_back(closest_joint(a, b, t, hands, hands));
    if (apart.back() < kRootsTooClose || limb_in_torso(a, b, t, limbs) || limb_in_torso(b, a, t, limbs)) ++through;
    if (t < step) continue;
    const P3 pa = at(a, t - step, root), pb = at(b, t - step, root);
    va.push_back(std::hypot(ra.x - pa.x, ra.z - pa.z));
    vb.push_back(std::hypot(rb.x - pb.x, rb.z - pb.z));
  }
  CoupleStats s;
  s.frames = n;
  s.root_distance_median = percentile(apart, 0.5);
  s.root_distance_p5 = percentile(apart, 0.05);
  s.root_distance_p95 = percentile(apart, 0.95);
  s.velocity_coupling = correlation(va, vb);
  s.interpenetration = static_cast<double>(through) / static_cast<double>(n);
  s.closest_joint_median = percentile(closest, 0.5);
  s.closest_joint_p5 = percentile(closest, 0.05);
  s.hands_median = percentile(held, 0.5);
  s.hands_p5 = percentile(held, 0.05);
  s.hands_meet_fraction = static_cast<double>(std::count_if(held.begin(), held.end(), [](double d) { return d < kHandsMeet; })) /
                          static_cast<double>(n);
  return s;
}

}  // namespace chor::eval
