// The camera frames the whole motion: every joint of every frame inside the
// image, the margin kept, and the picture upright (Y up is up on screen).
#include <algorithm>

#include <gtest/gtest.h>

#include "common/errors.hpp"
#include "render/camera.hpp"
#include "render_util.hpp"

namespace chor::render {
namespace {

struct Extent {
  double x0 = 1e9, x1 = -1e9, y0 = 1e9, y1 = -1e9;
};

Extent projected_extent(const Camera& cam, const Clip& clip) {
  Extent e;
  for (std::size_t t = 0; t < clip.frames(); ++t)
    for (std::size_t j = 0; j < clip.joints(); ++j) {
      const float* p = clip.frame(t) + j * 3;
      const auto q = cam.project({p[0], p[1], p[2]});
      EXPECT_TRUE(q.has_value());
      if (!q) continue;
      e.x0 = std::min(e.x0, q->x), e.x1 = std::max(e.x1, q->x);
      e.y0 = std::min(e.y0, q->y), e.y1 = std::max(e.y1, q->y);
    }
  return e;
}

TEST(RenderCamera, EveryJointOfEveryFrameLandsInsideTheImageWithTheMargin) {
  const Clip clip = test::wave_hand();
  for (bool ortho : {false, true})
    for (double yaw : {0.0, 30.0, 135.0, -90.0}) {
      const CameraSettings s{160, 120, yaw, 20, ortho, 0.06};
      const Camera cam(scene_box({&clip}), s);
      const Extent e = projected_extent(cam, clip);
      SCOPED_TRACE(testing::Message() << "yaw " << yaw << (ortho ? " orthographic" : " perspective"));
      EXPECT_GE(e.x0, 0.06 * 160 - 1e-6);
      EXPECT_LE(e.x1, 160 - 0.06 * 160 + 1e-6);
      EXPECT_GE(e.y0, 0.06 * 120 - 1e-6);
      EXPECT_LE(e.y1, 120 - 0.06 * 120 + 1e-6);
      // The motion fills the image along at least one side: the fit is not loose by more than the box's slack.
      EXPECT_GT(std::max((e.x1 - e.x0) / 160, (e.y1 - e.y0) / 120), 0.5);
    }
}

TEST(RenderCamera, UpIsUpAndTheYawTurnsTheView) {
  const BoundingBox box{{-1, 0, -1}, {1, 2, 1}};
  const Camera front(box, {200, 200, 0, 0, true, 0.05});
  // Looking from +Z: +Y goes up the screen (smaller pixel y), +X to the right.
  EXPECT_LT(front.project({0, 1.5, 0})->y, front.project({0, 0.5, 0})->y);
  EXPECT_GT(front.project({0.5, 1, 0})->x, front.project({-0.5, 1, 0})->x);
  // Looking from +X, +Z is to the left (right-handed).
  const Camera side(box, {200, 200, 90, 0, true, 0.05});
  EXPECT_LT(side.project({0, 1, 0.5})->x, side.project({0, 1, -0.5})->x);
}

TEST(RenderCamera, TheFacingYawLooksAtTheFigureFromTheFront) {
  // A Kinect user faces the sensor, i.e. -Z: the front view is from -Z (yaw 180).
  const double yaw = facing_yaw_deg(test::wave_hand());
  EXPECT_GT(std::abs(yaw), 150) << yaw;
  // A figure turned to face +X (right-handed, Y up: its right hip towards +Z).
  Clip turned;
  turned.skeleton = kinect25_skeleton();
  turned.positions.assign(25 * 3, 0);
  turned.positions[*turned.skeleton.find("HipLeft") * 3 + 2] = -0.1f;
  turned.positions[*turned.skeleton.find("HipRight") * 3 + 2] = 0.1f;
  EXPECT_NEAR(facing_yaw_deg(turned), 90, 1e-9);
  Clip no_hips = turned;
  no_hips.skeleton.names[*turned.skeleton.find("HipLeft")] = "Other";
  EXPECT_EQ(facing_yaw_deg(no_hips), 0);
}

// The waving figure carried 30 m along X over ten seconds.
Clip travelling(double metres) {
  Clip clip = test::wave_hand();
  for (std::size_t t = 0; t < clip.frames(); ++t)
    for (std::size_t j = 0; j < clip.joints(); ++j)
      clip.positions[(t * clip.joints() + j) * 3] += static_cast<float>(metres * t / clip.frames());
  return clip;
}

double figure_height_px(const Camera& cam, const Clip& clip, std::size_t t) {
  double lo = 1e9, hi = -1e9;
  for (std::size_t j = 0; j < clip.joints(); ++j) {
    const float* p = clip.frame(t) + j * 3;
    const double y = cam.project({p[0], p[1], p[2]})->y;
    lo = std::min(lo, y), hi = std::max(hi, y);
  }
  return hi - lo;
}

TEST(RenderCamera, AFollowingCameraKeepsATravellingDancerLargeAndInside) {
  const Clip clip = travelling(30);
  const CameraSettings s{640, 480, 0, 15, false, 0.06};
  const std::vector<Camera> fitted = camera_track({&clip}, clip.fps, s, CameraMode::Fit);
  const std::vector<Camera> follow = camera_track({&clip}, clip.fps, s, CameraMode::Follow);
  ASSERT_EQ(fitted.size(), 1u);
  ASSERT_EQ(follow.size(), clip.frames());
  const std::size_t mid = clip.frames() / 2;
  const double small = figure_height_px(fitted[0], clip, mid), large = figure_height_px(follow[mid], clip, mid);
  EXPECT_LT(small, 60) << "the whole-motion fit shows a 30 m journey: the dancer is small";
  EXPECT_GT(large, 4 * small);
  for (std::size_t t = 0; t < clip.frames(); ++t)
    for (std::size_t j = 0; j < clip.joints(); ++j) {
      const float* p = clip.frame(t) + j * 3;
      const auto q = follow[t].project({p[0], p[1], p[2]});
      ASSERT_TRUE(q);
      ASSERT_TRUE(q->x >= 0 && q->x <= 640 && q->y >= 0 && q->y <= 480) << "frame " << t << " joint " << j;
    }
  // The dancer stays put on screen while travelling: the root's pixel moves little from frame to frame.
  for (std::size_t t = 1; t < clip.frames(); ++t) {
    const float *r = clip.frame(t), *before = clip.frame(t - 1);
    EXPECT_NEAR(follow[t].project({r[0], r[1], r[2]})->x,
                follow[t - 1].project({before[0], before[1], before[2]})->x, 8);
  }
}

TEST(RenderCamera, AutoFollowsOnlyADancerWhoTravels) {
  const Clip still = test::wave_hand(), far = travelling(30);
  const CameraSettings s{640, 480, 0, 15, false, 0.06};
  EXPECT_EQ(camera_track({&still}, still.fps, s, CameraMode::Auto).size(), 1u);
  EXPECT_EQ(camera_track({&far}, far.fps, s, CameraMode::Auto).size(), far.frames());
  EXPECT_THROW(parse_camera_mode("orbit"), ParameterError);
}

}  // namespace
}  // namespace chor::render
