// Grounding: the share of frames a foot is on the floor, the root's height above it, the knees' bend.
#include "eval/grounding.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "motion/coordinates.hpp"
#include "motion/floor.hpp"
#include "motion/foot_plant.hpp"

namespace chor::eval {

namespace {

struct Leg {
  int hip, knee, ankle;
};

std::vector<Leg> legs(const Skeleton& s, const std::vector<int>& feet) {
  std::vector<Leg> out;
  for (int f : feet) {
    const int knee = s.parents[f];
    if (knee < 0 || std::find(feet.begin(), feet.end(), knee) != feet.end()) continue;
    if (const int hip = s.parents[knee]; hip >= 0) out.push_back({hip, knee, f});
  }
  return out;
}

double knee_angle(const float* frame, const Leg& leg) {
  const float *h = frame + 3 * leg.hip, *k = frame + 3 * leg.knee, *a = frame + 3 * leg.ankle;
  const double u[3] = {h[0] - k[0], h[1] - k[1], h[2] - k[2]}, v[3] = {a[0] - k[0], a[1] - k[1], a[2] - k[2]};
  const double nu = std::hypot(u[0], u[1], u[2]), nv = std::hypot(v[0], v[1], v[2]);
  if (!(nu > 0) || !(nv > 0)) return NAN;
  const double c = (u[0] * v[0] + u[1] * v[1] + u[2] * v[2]) / (nu * nv);
  return std::acos(std::clamp(c, -1.0, 1.0)) * 180.0 / M_PI;
}

}  // namespace

Grounding grounding(const ClipSet& clips, double margin_m) {
  Grounding g;
  std::vector<double> heights, angles;
  std::size_t on_floor = 0;
  for (const Clip* c : clips.clips) {
    if (c->frames() == 0) continue;
    const std::vector<int> feet = foot_joints(c->skeleton);
    const std::vector<Leg> clip_legs = legs(c->skeleton, feet);
    // Per frame, the lowest foot, as the floor a recording is stood on; the lowest joint where there are no feet.
    const std::vector<double> lowest = lowest_foot_heights({c}, true);
    const double floor = percentile(lowest, kFloorPercentile);
    const int root = root_joint(c->skeleton);
    for (std::size_t t = 0; t < c->frames(); ++t) {
      on_floor += lowest[t] <= floor + margin_m;
      heights.push_back(c->frame(t)[3 * root + 1] - floor);
      for (const Leg& leg : clip_legs)
        if (const double a = knee_angle(c->frame(t), leg); std::isfinite(a)) angles.push_back(a);
    }
    g.frames += c->frames();
  }
  if (g.frames == 0) return g;
  g.on_floor_fraction = static_cast<double>(on_floor) / static_cast<double>(g.frames);
  g.root_height_m = percentile(heights, 0.5);
  if (!angles.empty()) g.knee_angle_deg = percentile(angles, 0.5);
  return g;
}

nlohmann::json to_json(const Grounding& g) {
  auto number = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); };
  return {{"frames", g.frames},
          {"on_floor_fraction", number(g.on_floor_fraction)},
          {"root_height_m", number(g.root_height_m)},
          {"knee_angle_deg", number(g.knee_angle_deg)},
          {"margin_m", kGroundMargin}};
}

}  // namespace chor::eval
