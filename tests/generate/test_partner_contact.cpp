// Partners who touch (generate/partner_contact.hpp): a follower's arm takes
// a leader's hand in its reach and bends to it over the grip's frames, lets
// go of one out of it, steps out of the leader's body and toward a hand it
// holds at arm's length; on a real salsa recording's body.
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "generate/partner_contact.hpp"
#include "motion/import.hpp"
#include "motion/skeleton.hpp"
#include "tiny_run.hpp"

namespace chor::generate {
namespace {

struct Body {
  int shoulder = *kinect25_skeleton().find("ShoulderLeft"), elbow = *kinect25_skeleton().find("ElbowLeft"),
      wrist = *kinect25_skeleton().find("WristLeft"), hand = *kinect25_skeleton().find("HandLeft"),
      other_hand = *kinect25_skeleton().find("HandRight"), root = *kinect25_skeleton().find("SpineBase");
};
const Body kJ;

std::vector<float> dancer() {
  static const Clip clip = slice_frames(import_clip(test::salsa("01.bvh"), test::salsa_options()), 0, 1);
  EXPECT_TRUE(clip.skeleton.same_joints(kinect25_skeleton()));
  return {clip.frame(0), clip.frame(0) + 3 * clip.joints()};
}

double between(const float* a, int i, const float* b, int j) {
  return std::hypot(a[3 * i] - b[3 * j], a[3 * i + 1] - b[3 * j + 1], a[3 * i + 2] - b[3 * j + 2]);
}
double arm(const std::vector<float>& f) {
  return between(f.data(), kJ.shoulder, f.data(), kJ.elbow) + between(f.data(), kJ.elbow, f.data(), kJ.wrist);
}

// The follower's own body, 3 m off in X as a leader, one of its hands put at
// `span` arm's lengths from the follower's left shoulder, sideways and out.
std::vector<float> leader_offering(const std::vector<float>& follower, double span, int hand = kJ.hand) {
  std::vector<float> leader = follower;
  for (std::size_t v = 0; v < leader.size(); v += 3) leader[v] += 3.f;
  const double reach = span * arm(follower);
  leader[3 * hand] = follower[3 * kJ.shoulder] + static_cast<float>(reach * 0.6);
  leader[3 * hand + 1] = follower[3 * kJ.shoulder + 1] - static_cast<float>(reach * 0.48);
  leader[3 * hand + 2] = follower[3 * kJ.shoulder + 2] + static_cast<float>(reach * 0.64);
  return leader;
}

TEST(PartnerContact, AHandInReachIsTakenOverTheGripFramesEveryBoneKept) {
  const std::vector<float> sampled = dancer(), leader = leader_offering(sampled, 0.8);
  PartnerContact contact(kinect25_skeleton());
  ASSERT_TRUE(contact.usable());
  const double apart = between(sampled.data(), kJ.hand, leader.data(), kJ.hand);
  std::vector<float> f = sampled;
  ASSERT_TRUE(contact.hold(leader.data(), f.data()));
  const double first = between(f.data(), kJ.hand, leader.data(), kJ.hand);
  EXPECT_LT(first, apart);  // eased in: partway after one frame
  EXPECT_GT(first, 0.01);
  for (int k = 1; k < PartnerContact::kGripFrames; ++k) f = sampled, contact.hold(leader.data(), f.data());
  EXPECT_LT(between(f.data(), kJ.hand, leader.data(), kJ.hand), 1e-4);  // hand on hand
  for (auto [a, b] : {std::pair{kJ.shoulder, kJ.elbow}, {kJ.elbow, kJ.wrist}, {kJ.wrist, kJ.hand}})
    EXPECT_NEAR(between(f.data(), a, f.data(), b), between(sampled.data(), a, sampled.data(), b), 1e-5);
  // The rest of the body as sampled: only the left arm below the shoulder moves.
  const std::vector<std::string> moved = {"ElbowLeft", "WristLeft", "HandLeft", "HandTipLeft", "ThumbLeft"};
  for (std::size_t j = 0; j < kinect25_skeleton().size(); ++j) {
    if (std::find(moved.begin(), moved.end(), kinect25_skeleton().names[j]) != moved.end()) continue;
    EXPECT_EQ(between(f.data(), int(j), sampled.data(), int(j)), 0.0) << kinect25_skeleton().names[j];
  }
}

TEST(PartnerContact, AHandOutOfReachOrOnTheLeadersOwnBodyIsNotTaken) {
  const std::vector<float> sampled = dancer();
  PartnerContact far(kinect25_skeleton());
  std::vector<float> f = sampled;
  EXPECT_FALSE(far.hold(leader_offering(sampled, 1.5).data(), f.data()));
  EXPECT_EQ(f, sampled);
  // Near enough, but on the leader's own spine: the leader stands 0.3 m off, its hand held to its belly.
  std::vector<float> leader = sampled;
  for (std::size_t v = 0; v < leader.size(); v += 3) leader[v] += 0.3f;
  for (int axis = 0; axis < 3; ++axis) leader[3 * kJ.hand + axis] = leader[3 * kJ.root + axis] + (axis == 1 ? 0.1f : 0.f);
  leader[3 * kJ.other_hand + 1] += 5.f;  // the other out of reach
  PartnerContact own(kinect25_skeleton());
  f = sampled;
  EXPECT_FALSE(own.hold(leader.data(), f.data()));
  EXPECT_EQ(f, sampled);
}

TEST(PartnerContact, AHandThatGoesOutOfReachIsLetGoOverTheGripFrames) {
  const std::vector<float> sampled = dancer(), offered = leader_offering(sampled, 0.8),
                           gone = leader_offering(sampled, 1.6);
  PartnerContact contact(kinect25_skeleton());
  std::vector<float> f;
  for (int k = 0; k < PartnerContact::kGripFrames; ++k) f = sampled, contact.hold(offered.data(), f.data());
  f = sampled;
  EXPECT_TRUE(contact.hold(gone.data(), f.data()));  // still let go of, partway
  EXPECT_NE(f, sampled);
  for (int k = 1; k < PartnerContact::kGripFrames; ++k) f = sampled, contact.hold(gone.data(), f.data());
  f = sampled;
  EXPECT_FALSE(contact.hold(gone.data(), f.data()));
  EXPECT_EQ(f, sampled);
}

TEST(PartnerContact, TheFollowerStepsOutOfTheLeadersBody) {
  std::vector<float> follower = dancer(), leader = follower;
  for (std::size_t v = 0; v < leader.size(); v += 3) leader[v] += 0.05f;  // 5 cm to its left: one body in another
  PartnerContact contact(kinect25_skeleton());
  EXPECT_EQ(contact.step(leader.data()), (std::array<double, 2>{0, 0}));  // no frame of its own yet
  contact.hold(leader.data(), follower.data());
  const std::array<double, 2> out = contact.step(leader.data());
  EXPECT_LT(out[0], 0);  // away from the leader
  const double by = std::hypot(out[0], out[1]);
  EXPECT_GE(by, PartnerContact::kRoom - 0.05 - 1e-6);  // the roots alone need 10 cm
  EXPECT_LE(by, PartnerContact::kRoom + 1e-6);
  std::vector<float> apart = leader;
  for (std::size_t v = 0; v < apart.size(); v += 3) apart[v] += 3.f;
  PartnerContact alone(kinect25_skeleton());  // nothing overlaps and no hand is held: no step
  alone.hold(apart.data(), follower.data());
  EXPECT_EQ(alone.step(apart.data()), (std::array<double, 2>{0, 0}));
}

TEST(PartnerContact, AHandHeldAtArmsLengthDrawsTheFollowerToIt) {
  const std::vector<float> sampled = dancer(), leader = leader_offering(sampled, 1.1);
  PartnerContact contact(kinect25_skeleton());
  std::vector<float> f;
  for (int k = 0; k < PartnerContact::kGripFrames; ++k) f = sampled, contact.hold(leader.data(), f.data());
  const std::array<double, 2> out = contact.step(leader.data());
  const double dx = leader[3 * kJ.hand] - f[3 * kJ.shoulder], dz = leader[3 * kJ.hand + 2] - f[3 * kJ.shoulder + 2];
  EXPECT_GT(out[0] * dx + out[1] * dz, 0);  // toward the hand
  // A share of the excess over the slack: the held hand lies about 1.1 arms off, the slack is 0.9.
  EXPECT_GT(std::hypot(out[0], out[1]), 0.5 * PartnerContact::kHoldPull * 0.1 * arm(sampled));
  EXPECT_LT(std::hypot(out[0], out[1]), PartnerContact::kHoldPull * 0.3 * arm(sampled));
}

}  // namespace
}  // namespace chor::generate
