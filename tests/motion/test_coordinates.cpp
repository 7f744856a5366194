// Model coordinates: world positions, or root-relative pose + root velocity
// (rotations: test_rotation_coordinates.cpp).
#include <cmath>

#include <gtest/gtest.h>

#include "motion/coordinates.hpp"
#include "motion/skeleton.hpp"

namespace chor {
namespace {

// Two joints, the root listed second: child b hangs 1 m above the root.
Clip walking_clip() {
  Clip clip;
  clip.skeleton.names = {"b", "root"};
  clip.skeleton.parents = {1, -1};
  // The root walks +0.1 m in X and -0.2 m in Z a frame at height 0.9 + 0.01 t.
  for (int t = 0; t < 4; ++t) {
    const float x = 0.1f * t, y = 0.9f + 0.01f * t, z = -0.2f * t;
    const float frame[6] = {x + 0.3f, y + 1.f, z, x, y, z};
    clip.positions.insert(clip.positions.end(), frame, frame + 6);
  }
  return clip;
}

TEST(Coordinates, NamesParseBackAndUnknownOnesDoNot) {
  for (Coordinates c : {Coordinates::World, Coordinates::RootRelative, Coordinates::Rotations})
    EXPECT_EQ(parse_coordinates(to_string(c)), c);
  EXPECT_FALSE(parse_coordinates("relative"));
  EXPECT_EQ(root_joint(walking_clip().skeleton), 1);
}

TEST(Coordinates, RootRelativeFramesHoldThePoseTheRootHeightAndItsFloorVelocity) {
  const Clip clip = walking_clip();
  const std::vector<float> f = encode_clip(Coordinates::RootRelative, clip);
  ASSERT_EQ(f.size(), clip.positions.size());
  for (int t = 0; t < 4; ++t) {
    const float* m = f.data() + 6 * t;
    EXPECT_NEAR(m[0], 0.3f, 1e-6);  // b relative to the root
    EXPECT_NEAR(m[1], 1.f, 1e-6);
    EXPECT_NEAR(m[2], 0.f, 1e-6);
    EXPECT_NEAR(m[3], 0.1f, 1e-6) << "frame " << t << ": X velocity (frame 0 moves as frame 1)";
    EXPECT_NEAR(m[4], 0.9f + 0.01f * t, 1e-6) << "height, not its change";
    EXPECT_NEAR(m[5], -0.2f, 1e-6);
  }
  EXPECT_EQ(encode_clip(Coordinates::World, clip), clip.positions);
}

TEST(Coordinates, DecodingFrameByFrameGivesThePositionsBack) {
  const Skeleton& k = kinect25_skeleton();
  Clip clip;
  clip.skeleton = k;
  for (int t = 0; t < 30; ++t)
    for (std::size_t v = 0; v < 75; ++v) clip.positions.push_back(std::sin(0.37f * v + 0.11f * t) * (1 + v % 3));
  for (Coordinates coords : {Coordinates::World, Coordinates::RootRelative}) {
    const std::vector<float> f = encode_clip(coords, clip);
    std::vector<float> frame(clip.frame(0), clip.frame(0) + 75), next(75);
    for (int t = 1; t < 30; ++t) {
      decode_frame(coords, 0, 25, f.data() + 75 * t, frame.data(), next.data());
      for (std::size_t v = 0; v < 75; ++v) ASSERT_NEAR(next[v], clip.frame(t)[v], 1e-5) << to_string(coords) << " frame " << t;
      std::vector<float> again(75);
      encode_frame(coords, 0, 25, next.data(), frame.data(), again.data());
      for (std::size_t v = 0; v < 75; ++v) ASSERT_NEAR(again[v], f[75 * t + v], 1e-5);
      frame = next;
    }
  }
}

}  // namespace
}  // namespace chor
