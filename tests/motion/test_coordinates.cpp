// Model coordinates: world positions, or root-relative pose + root velocity
// (rotations: test_rotation_coordinates.cpp).
#include <cmath>

#include <gtest/gtest.h>

#include "motion/coordinates.hpp"
#include "motion/foot_plant.hpp"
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
  for (Coordinates c : {Coordinates::World, Coordinates::RootRelative, Coordinates::Grounded, Coordinates::Rotations})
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

// A standing body on kinect25: the root 0.9 m up, the feet (FootLeft 15,
// FootRight 19) 0.05 and 0.02 m above the floor, every other joint 1 m up.
std::vector<float> standing_frame() {
  std::vector<float> p(75, 0.f);
  for (int j = 0; j < 25; ++j) p[3 * j + 1] = 1.f;
  p[1] = 0.9f;
  p[3 * 14 + 1] = 0.1f, p[3 * 18 + 1] = 0.08f;  // ankles
  p[3 * 15 + 1] = 0.05f, p[3 * 19 + 1] = 0.02f;
  p[3 * 15 + 0] = 0.3f;                            // the left foot stepped out
  return p;
}

TEST(Coordinates, GroundedFramesHoldTheLowestFootsHeightAndDecodeTheRootAboveIt) {
  const std::vector<int> feet = foot_joints_or_all(kinect25_skeleton());
  EXPECT_EQ(feet, (std::vector<int>{14, 15, 18, 19}));
  const std::vector<float> p = standing_frame();
  const float before[3] = {0, 0.9f, 0};
  std::vector<float> grounded(75), relative(75), back(75);
  encode_frame(Coordinates::Grounded, 0, 25, p.data(), before, grounded.data(), feet);
  encode_frame(Coordinates::RootRelative, 0, 25, p.data(), before, relative.data());
  EXPECT_FLOAT_EQ(grounded[1], 0.02f) << "the right foot's height, not the root's 0.9";
  EXPECT_FLOAT_EQ(relative[1], 0.9f);
  for (int v = 3; v < 75; ++v) EXPECT_EQ(grounded[v], relative[v]) << "the pose is root-relative's";
  // A sampled height of 0 puts the lowest foot on the floor and the root 0.88 m above it.
  grounded[1] = 0.f;
  decode_frame(Coordinates::Grounded, 0, 25, grounded.data(), before, back.data(), feet);
  EXPECT_NEAR(back[1], 0.88f, 1e-6);
  EXPECT_NEAR(back[3 * 19 + 1], 0.f, 1e-6);
  EXPECT_NEAR(back[3 * 15 + 1], 0.03f, 1e-6);
  // The pose lowers the feet 10 cm: the root comes down with them, the feet stay on the floor.
  for (int j : feet) grounded[3 * j + 1] -= 0.1f;
  decode_frame(Coordinates::Grounded, 0, 25, grounded.data(), before, back.data(), feet);
  EXPECT_NEAR(back[1], 0.98f, 1e-6) << "the legs reach 10 cm further: the root stands higher";
  EXPECT_NEAR(back[3 * 19 + 1], 0.f, 1e-6);
}

TEST(Coordinates, AGroundedBodyWithoutFeetStandsOnItsLowestJoint) {
  const std::vector<float> f = encode_clip(Coordinates::Grounded, walking_clip());
  EXPECT_NEAR(f[4], 0.9f, 1e-6) << "the root is the lowest joint";
}

TEST(Coordinates, DecodingFrameByFrameGivesThePositionsBack) {
  const Skeleton& k = kinect25_skeleton();
  Clip clip;
  clip.skeleton = k;
  for (int t = 0; t < 30; ++t)
    for (std::size_t v = 0; v < 75; ++v) clip.positions.push_back(std::sin(0.37f * v + 0.11f * t) * (1 + v % 3));
  const std::vector<int> feet = foot_joints_or_all(k);
  for (Coordinates coords : {Coordinates::World, Coordinates::RootRelative, Coordinates::Grounded}) {
    const std::vector<float> f = encode_clip(coords, clip);
    std::vector<float> frame(clip.frame(0), clip.frame(0) + 75), next(75);
    for (int t = 1; t < 30; ++t) {
      decode_frame(coords, 0, 25, f.data() + 75 * t, frame.data(), next.data(), feet);
      for (std::size_t v = 0; v < 75; ++v) ASSERT_NEAR(next[v], clip.frame(t)[v], 1e-5) << to_string(coords) << " frame " << t;
      std::vector<float> again(75);
      encode_frame(coords, 0, 25, next.data(), frame.data(), again.data(), feet);
      for (std::size_t v = 0; v < 75; ++v) ASSERT_NEAR(again[v], f[75 * t + v], 1e-5);
      frame = next;
    }
  }
}

}  // namespace
}  // namespace chor
