#include "render/camera.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include <fmt/format.h>

#include "common/errors.hpp"
#include "motion/coordinates.hpp"

namespace chor::render {

namespace {

Vec3 sub(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
Vec3 normalized(const Vec3& a) {
  const double n = std::sqrt(dot(a, a));
  return {a[0] / n, a[1] / n, a[2] / n};
}

std::vector<Vec3> corners(const BoundingBox& b) {
  std::vector<Vec3> c;
  for (int i = 0; i < 8; ++i)
    c.push_back({(i & 1 ? b.max : b.min)[0], (i & 2 ? b.max : b.min)[1], (i & 4 ? b.max : b.min)[2]});
  return c;
}

// A perspective camera this many box radii away sees the box at about 35 degrees.
constexpr double kDistanceInRadii = 3.2;
// A box thinner than this (one still pose, a point) is widened so the fit stays finite.
constexpr double kMinRadius = 0.25;

// The pair of joints at the hips: "HipLeft"/"HipRight" (Kinect), "lThigh"/"rThigh" (CMU), "LeftUpLeg"/"RightUpLeg".
std::optional<std::pair<std::size_t, std::size_t>> hip_pair(const Skeleton& skeleton) {
  for (const char* part : {"Hip", "Thigh", "UpLeg"})
    for (const auto& [l, r] : std::vector<std::pair<std::string, std::string>>{
             {std::string(part) + "Left", std::string(part) + "Right"},
             {"Left" + std::string(part), "Right" + std::string(part)},
             {"l" + std::string(part), "r" + std::string(part)}}) {
      const auto a = skeleton.find(l), b = skeleton.find(r);
      if (a && b) return std::pair{*a, *b};
    }
  return std::nullopt;
}

// The mean of the figures' roots in frame t (a figure past its end holds its last frame).
Vec3 roots_at(const std::vector<const Clip*>& clips, std::size_t t) {
  Vec3 sum{0, 0, 0};
  int n = 0;
  for (const Clip* c : clips) {
    if (c->frames() == 0) continue;
    const int root = root_joint(c->skeleton);
    const float* f = c->frame(std::min(t, c->frames() - 1));
    for (int k = 0; k < 3; ++k) sum[k] += f[root * 3 + k];
    ++n;
  }
  return n ? Vec3{sum[0] / n, sum[1] / n, sum[2] / n} : sum;
}

// The roots' path, averaged over a centred window of `window` frames that
// narrows near the ends, so that the camera neither lags nor leads there.
std::vector<Vec3> smoothed_path(const std::vector<const Clip*>& clips, std::size_t frames, std::size_t window) {
  std::vector<Vec3> raw(frames), out(frames);
  for (std::size_t t = 0; t < frames; ++t) raw[t] = roots_at(clips, t);
  const std::size_t half = window / 2;
  for (std::size_t t = 0; t < frames; ++t) {
    const std::size_t h = std::min({half, t, frames - 1 - t}), a = t - h, b = t + h + 1;
    Vec3 sum{0, 0, 0};
    for (std::size_t u = a; u < b; ++u)
      for (int k = 0; k < 3; ++k) sum[k] += raw[u][k];
    for (int k = 0; k < 3; ++k) out[t][k] = sum[k] / static_cast<double>(b - a);
  }
  return out;
}

// The box, relative to the path, that holds every joint of every frame.
BoundingBox box_around_path(const std::vector<const Clip*>& clips, const std::vector<Vec3>& path) {
  BoundingBox box{{1e300, 1e300, 1e300}, {-1e300, -1e300, -1e300}};
  for (const Clip* c : clips)
    for (std::size_t t = 0; t < c->frames() && t < path.size(); ++t)
      for (std::size_t j = 0; j < c->joints(); ++j)
        for (int k = 0; k < 3; ++k) {
          const double v = c->frame(t)[j * 3 + k] - path[t][k];
          box.min[k] = std::min(box.min[k], v), box.max[k] = std::max(box.max[k], v);
        }
  return box;
}

double radius_of(const BoundingBox& b) { return std::sqrt(dot(sub(b.max, b.min), sub(b.max, b.min))) / 2; }

// Auto follows when the whole motion's box is this many times the followed box.
constexpr double kFollowWhenTravelling = 2.5;

}  // namespace

CameraMode parse_camera_mode(const std::string& text) {
  if (text == "auto") return CameraMode::Auto;
  if (text == "fit") return CameraMode::Fit;
  if (text == "follow") return CameraMode::Follow;
  throw ParameterError(fmt::format("--camera: '{}' is not auto, fit or follow", text));
}

std::vector<Camera> camera_track(const std::vector<const Clip*>& clips, double fps, const CameraSettings& settings,
                                 CameraMode mode, double smoothing_seconds) {
  const BoundingBox whole = scene_box(clips);
  std::size_t frames = 0;
  for (const Clip* c : clips) frames = std::max(frames, c->frames());
  if (mode == CameraMode::Fit || frames == 0) return {Camera(whole, settings)};
  const auto window = static_cast<std::size_t>(std::max(1.0, std::round(smoothing_seconds * fps)));
  const std::vector<Vec3> path = smoothed_path(clips, frames, window);
  const BoundingBox around = box_around_path(clips, path);
  if (mode == CameraMode::Auto && radius_of(whole) < kFollowWhenTravelling * radius_of(around))
    return {Camera(whole, settings)};
  std::vector<Camera> track;
  track.reserve(frames);
  for (std::size_t t = 0; t < frames; ++t) {
    BoundingBox box = around;
    for (int k = 0; k < 3; ++k) box.min[k] += path[t][k], box.max[k] += path[t][k];
    track.emplace_back(box, settings);
  }
  return track;
}

double facing_yaw_deg(const Clip& clip) {
  const auto hips = hip_pair(clip.skeleton);
  if (!hips) return 0;
  const std::size_t n = std::min(clip.frames(), static_cast<std::size_t>(std::max(1.0, clip.fps)));
  double dx = 0, dz = 0;
  for (std::size_t t = 0; t < n; ++t) {
    const float* f = clip.frame(t);
    dx += f[hips->second * 3] - f[hips->first * 3];
    dz += f[hips->second * 3 + 2] - f[hips->first * 3 + 2];
  }
  if (std::hypot(dx, dz) < 1e-9) return 0;
  // Facing = up x (right - left) = (dz, 0, -dx); the yaw of a camera on that side.
  return std::atan2(dz, -dx) * 180 / std::numbers::pi;
}

Camera::Camera(const BoundingBox& box, const CameraSettings& s) : settings_(s) {
  if (s.width < 1 || s.height < 1) throw ParameterError("camera: the image needs a positive size");
  const double yaw = s.yaw_deg * std::numbers::pi / 180, el = s.elevation_deg * std::numbers::pi / 180;
  if (!(std::abs(el) < std::numbers::pi / 2 - 1e-3))
    throw ParameterError("--elevation: must be between -89.9 and 89.9 degrees");
  const Vec3 centre = {(box.min[0] + box.max[0]) / 2, (box.min[1] + box.max[1]) / 2, (box.min[2] + box.max[2]) / 2};
  const double radius = std::max(std::sqrt(dot(sub(box.max, box.min), sub(box.max, box.min))) / 2, kMinRadius);
  const Vec3 towards_eye = {std::sin(yaw) * std::cos(el), std::sin(el), std::cos(yaw) * std::cos(el)};
  eye_ = {centre[0] + kDistanceInRadii * radius * towards_eye[0], centre[1] + kDistanceInRadii * radius * towards_eye[1],
          centre[2] + kDistanceInRadii * radius * towards_eye[2]};
  forward_ = {-towards_eye[0], -towards_eye[1], -towards_eye[2]};
  right_ = normalized(cross(forward_, {0, 1, 0}));
  up_ = cross(right_, forward_);
  // The box's projection is convex and holds every point's, so its corners bound the fit.
  double lo_x = std::numeric_limits<double>::max(), lo_y = lo_x, hi_x = -lo_x, hi_y = -lo_x;
  for (const Vec3& c : corners(box)) {
    const Point2 q = *to_plane(c);
    lo_x = std::min(lo_x, q.x), hi_x = std::max(hi_x, q.x);
    lo_y = std::min(lo_y, q.y), hi_y = std::max(hi_y, q.y);
  }
  const double usable_w = s.width * (1 - 2 * s.margin), usable_h = s.height * (1 - 2 * s.margin);
  focal_ = std::min(usable_w / std::max(hi_x - lo_x, 1e-9), usable_h / std::max(hi_y - lo_y, 1e-9));
  plane_centre_ = {(lo_x + hi_x) / 2, (lo_y + hi_y) / 2};
}

Vec3 Camera::to_view(const Vec3& p) const {
  const Vec3 d = sub(p, eye_);
  return {dot(d, right_), dot(d, up_), dot(d, forward_)};
}

std::optional<Point2> Camera::to_plane(const Vec3& p) const {
  const Vec3 v = to_view(p);
  if (settings_.orthographic) return Point2{v[0], v[1]};
  if (v[2] < 1e-3) return std::nullopt;
  return Point2{v[0] / v[2], v[1] / v[2]};
}

std::optional<Point2> Camera::project(const Vec3& p) const {
  const std::optional<Point2> q = to_plane(p);
  if (!q) return std::nullopt;
  return Point2{settings_.width / 2.0 + focal_ * (q->x - plane_centre_.x),
                settings_.height / 2.0 - focal_ * (q->y - plane_centre_.y)};
}

double Camera::scale_at(const Vec3& p) const {
  if (settings_.orthographic) return focal_;
  return focal_ / std::max(to_view(p)[2], 1e-3);
}

BoundingBox scene_box(const std::vector<const Clip*>& clips) {
  BoundingBox box;
  bool any = false;
  for (const Clip* clip : clips) {
    if (clip->frames() == 0) continue;
    const BoundingBox b = bounding_box(*clip);
    for (int k = 0; k < 3; ++k) {
      box.min[k] = any ? std::min(box.min[k], b.min[k]) : b.min[k];
      box.max[k] = any ? std::max(box.max[k], b.max[k]) : b.max[k];
    }
    any = true;
  }
  return box;
}

}  // namespace chor::render
