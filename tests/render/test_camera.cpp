// The camera frames the whole motion: every joint of every frame inside the
// image, the margin kept, and the picture upright (Y up is up on screen).
#include <algorithm>

#include <gtest/gtest.h>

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

}  // namespace
}  // namespace chor::render
