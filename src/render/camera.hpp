// A fixed camera for a whole render: it looks at the motion from a yaw and an
// elevation and is fitted so that every joint of every frame lands inside the
// image with a margin. World: metres, Y up, right-handed; image: pixels, x to
// the right, y down.
#pragma once
#include <optional>
#include <string>
#include <vector>

#include "motion/clip.hpp"

namespace chor::render {

struct Point2 {
  double x = 0, y = 0;
};

struct CameraSettings {
  int width = 640, height = 480;
  double yaw_deg = 30;        // around Y; 0 looks from +Z towards -Z, 90 from +X
  double elevation_deg = 15;  // above the horizon
  bool orthographic = false;
  double margin = 0.06;       // of each image side, left free around the motion
};

class Camera {
 public:
  // Fitted to `box` (world): the box's projection is centred and fills the
  // image but for the margin. Perspective keeps every point of the box in front.
  Camera(const BoundingBox& box, const CameraSettings& settings);

  // The pixel a world point lands on; none behind the camera (perspective).
  std::optional<Point2> project(const Vec3& p) const;
  // Pixels per metre at world point `p` (for sizes such as the head's circle).
  double scale_at(const Vec3& p) const;
  int width() const { return settings_.width; }
  int height() const { return settings_.height; }

 private:
  // View coordinates before the fit: along right, up, and depth in front.
  Vec3 to_view(const Vec3& p) const;
  std::optional<Point2> to_plane(const Vec3& p) const;

  CameraSettings settings_;
  Vec3 eye_{}, right_{}, up_{}, forward_{};
  double focal_ = 1;           // pixels per plane unit
  Point2 plane_centre_{};      // the plane point that goes to the image centre
};

// The direction a figure faces over its first second, as a camera yaw (a
// camera at this yaw sees it from the front): the horizontal normal of its
// left-to-right hip line (hips, thighs or up-legs named Left/Right or l/r).
// 0 when no such pair of joints is found.
double facing_yaw_deg(const Clip& clip);

// The box around every joint of every frame of `clips`.
BoundingBox scene_box(const std::vector<const Clip*>& clips);

// How the camera moves over a render: fitted once to the whole motion, or
// following the figures' roots at a fixed distance; auto follows only when
// the figures travel so far that the fitted camera would show them small.
enum class CameraMode { Auto, Fit, Follow };
CameraMode parse_camera_mode(const std::string& text);

// One camera a frame (one in all when fitted). A following camera is fitted
// to a box of fixed size around the roots' mean, smoothed over
// `smoothing_seconds`, that holds every joint of every frame.
std::vector<Camera> camera_track(const std::vector<const Clip*>& clips, double fps, const CameraSettings& settings,
                                 CameraMode mode, double smoothing_seconds = 1.0);

}  // namespace chor::render
