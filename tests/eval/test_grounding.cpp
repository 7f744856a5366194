// Grounding on hand-made dancers: how often a foot is on the clip's floor,
// the root's height above it and the knees' bend, worked out by hand; and a
// couple whose hands are a known distance apart.
#include <cmath>

#include <gtest/gtest.h>

#include "eval/couple.hpp"
#include "eval/grounding.hpp"
#include "synthetic_clip.hpp"

namespace chor::eval {
namespace {

constexpr double kPi = 3.14159265358979323846;

std::size_t at(const char* name) { return *kinect25_skeleton().find(name); }

// A Kinect25 dancer standing at x with both knees bent to `knee_deg` (the
// shins swung forward in +Z), its ankles `lift` above y = 0, every other joint
// (the torso, the arms) at the root's place 0.3 m up.
std::vector<Vec3> dancer(double x, double knee_deg, double lift) {
  const double thigh = 0.45, shin = 0.45, bend = kPi - knee_deg * kPi / 180;
  const double knee_y = lift + shin * std::cos(bend), hip_y = knee_y + thigh;
  std::vector<Vec3> joints(25, Vec3{x, hip_y + 0.3, 0});
  joints[at("SpineBase")] = {x, hip_y, 0};
  for (const auto& [side, dx] : {std::pair{"Left", -0.1}, {"Right", 0.1}}) {
    const std::string s = side;
    joints[at(("Hip" + s).c_str())] = {x + dx, hip_y, 0};
    joints[at(("Knee" + s).c_str())] = {x + dx, knee_y, 0};
    joints[at(("Ankle" + s).c_str())] = {x + dx, lift, shin * std::sin(bend)};
    joints[at(("Foot" + s).c_str())] = {x + dx, lift, shin * std::sin(bend) + 0.1};
  }
  return joints;
}

TEST(Grounding, AStandingDancerWithBentKneesAndAJump) {
  // 100 frames: 90 standing (ankles at 5 cm), then 10 in the air (ankles at 40 cm), knees at 120 degrees.
  const Clip c = test::sampled_clip("jump", kinect25_skeleton(), 30, 100.0 / 30, [](double s) {
    return dancer(0, 120, std::lround(s * 30) < 90 ? 0.05 : 0.40);
  });
  const std::vector<Clip> clips = {c};
  const Grounding g = grounding(clips);
  EXPECT_EQ(g.frames, 100u);
  EXPECT_NEAR(g.on_floor_fraction, 0.90, 1e-9);
  // Floor: the 5th percentile of the lowest foot joint, 0.05; the root 0.45 + 0.45 cos 60 = 0.675 above the ankles.
  EXPECT_NEAR(g.root_height_m, 0.675, 1e-5);
  EXPECT_NEAR(g.knee_angle_deg, 120, 1e-3);
}

TEST(Grounding, EachClipStandsOnItsOwnFloorAndStraightLegsAre180) {
  const auto standing = [](double lift) {
    return test::sampled_clip("stand", kinect25_skeleton(), 30, 2, [=](double) { return dancer(0, 180, lift); });
  };
  const std::vector<Clip> clips = {standing(0.0), standing(0.5)};  // one on a stage half a metre up
  const Grounding g = grounding(clips);
  EXPECT_NEAR(g.on_floor_fraction, 1.0, 1e-12);
  EXPECT_NEAR(g.root_height_m, 0.90, 1e-5);
  EXPECT_NEAR(g.knee_angle_deg, 180, 0.1);
  EXPECT_TRUE(std::isnan(grounding(ClipSet{}).root_height_m));
}

TEST(CoupleHands, HandsHeldAFewCentimetresApart) {
  // Two dancers 0.6 m apart over the floor, facing each other, each reaching
  // out: the first's right hand tip at x = 0.27, the second's left at x = 0.33.
  const auto reach = [](double x, double hand_x, const char* side) {
    std::vector<Vec3> j = dancer(x, 170, 0.05);
    const double y = j[at("Head")][1];  // every hand joint at the height the dancer's arms rest at
    j[at((std::string("HandTip") + side).c_str())] = {hand_x, y, 0};
    return j;
  };
  const Clip a = test::sampled_clip("a", kinect25_skeleton(), 30, 1, [&](double) { return reach(0.0, 0.27, "Right"); });
  const Clip b = test::sampled_clip("b", kinect25_skeleton(), 30, 1, [&](double) { return reach(0.6, 0.33, "Left"); });
  const CoupleStats s = couple_stats(a, b, "couple");
  EXPECT_NEAR(s.hands_median, 0.06, 1e-5);
  EXPECT_NEAR(s.hands_p5, 0.06, 1e-5);
  EXPECT_DOUBLE_EQ(s.hands_meet_fraction, 1.0);
  // Apart: the other's hands all at its root's x, 1.6 m.
  const Clip far = test::sampled_clip("c", kinect25_skeleton(), 30, 1, [&](double) { return dancer(1.6, 170, 0.05); });
  const CoupleStats apart = couple_stats(a, far, "couple");
  EXPECT_NEAR(apart.hands_median, 1.6 - 0.27, 1e-5) << "a's hand tip to the other's hands at its root's x";
  EXPECT_DOUBLE_EQ(apart.hands_meet_fraction, 0.0);
}

}  // namespace
}  // namespace chor::eval
