// Two-bone reach (motion/limb_reach.hpp): the end joint comes to the target,
// or as near as the limb reaches, its bones keep their lengths, the joints
// below it move with it.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "motion/limb_reach.hpp"

namespace chor {
namespace {

// Joints: 0 the shoulder, 1 the elbow, 2 the wrist, 3 the hand. A bent arm: upper 0.3, lower 0.25, hand 0.08.
std::vector<float> bent_arm() { return {0, 1.4f, 0, 0.3f, 1.4f, 0, 0.3f, 1.15f, 0, 0.3f, 1.07f, 0}; }

double between(const std::vector<float>& f, int a, int b) {
  return std::hypot(f[3 * a] - f[3 * b], f[3 * a + 1] - f[3 * b + 1], f[3 * a + 2] - f[3 * b + 2]);
}

TEST(LimbReach, TheEndComesToATargetInReachEveryBoneKept) {
  std::vector<float> f = bent_arm();
  const double target[3] = {0.2, 1.2, 0.25};
  ASSERT_TRUE(reach_two_bone(f.data(), 0, 1, 2, {3}, target));
  EXPECT_NEAR(f[6], 0.2, 1e-6);
  EXPECT_NEAR(f[7], 1.2, 1e-6);
  EXPECT_NEAR(f[8], 0.25, 1e-6);
  EXPECT_NEAR(between(f, 0, 1), 0.3, 1e-6);
  EXPECT_NEAR(between(f, 1, 2), 0.25, 1e-6);
  EXPECT_NEAR(between(f, 2, 3), 0.08, 1e-6);  // the hand moved with the wrist
  EXPECT_EQ(f[0], 0.f);                       // the shoulder stays
  EXPECT_EQ(f[1], 1.4f);
}

TEST(LimbReach, ATargetBeyondReachGetsTheStretchedArmPointingAtIt) {
  std::vector<float> f = bent_arm();
  const double target[3] = {0, 1.4, 2.0};  // 2 m ahead: the arm reaches 0.55
  ASSERT_TRUE(reach_two_bone(f.data(), 0, 1, 2, {3}, target));
  EXPECT_NEAR(between(f, 0, 2), 0.55, 1e-5);
  EXPECT_NEAR(f[6], 0, 1e-3);
  EXPECT_NEAR(f[8], 0.55, 1e-5);
  EXPECT_NEAR(between(f, 0, 1), 0.3, 1e-6);
}

TEST(LimbReach, AStraightLimbOrABoneOfNoLengthIsLeftAsItIs) {
  std::vector<float> straight = {0, 1, 0, 0, 0.7f, 0, 0, 0.45f, 0, 0, 0.4f, 0};
  const std::vector<float> before = straight;
  const double on_its_line[3] = {0, 0.6, 0};  // no side to swing the elbow to
  EXPECT_FALSE(reach_two_bone(straight.data(), 0, 1, 2, {3}, on_its_line));
  EXPECT_EQ(straight, before);
  std::vector<float> folded = {0, 1, 0, 0, 1, 0, 0.2f, 1, 0, 0.3f, 1, 0};  // upper bone of length 0
  const std::vector<float> kept = folded;
  const double target[3] = {0.1, 0.9, 0.1};
  EXPECT_FALSE(reach_two_bone(folded.data(), 0, 1, 2, {3}, target));
  EXPECT_EQ(folded, kept);
}

}  // namespace
}  // namespace chor
