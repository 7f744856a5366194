// Two dancers in one clip (motion/couple_clip.hpp): the couple's skeleton, its
// dancers out and back, swapping who leads, and what refuses a couple.
#include <gtest/gtest.h>

#include "common/errors.hpp"
#include "motion/augment.hpp"
#include "motion/bvh.hpp"
#include "motion/coordinates.hpp"
#include "motion/couple_clip.hpp"
#include "motion/import.hpp"
#include "salsa_couples.hpp"

namespace chor {
namespace {

// 60 frames of the real salsa partners of take 01 (files 01 and 16) on Kinect25 at 30 fps.
Clip salsa_dancer(const std::string& number) { return test::salsa_dancer(number, 300, 360); }

const Clip& salsa_couple() {
  static const Clip couple = join_dancers(salsa_dancer("01"), salsa_dancer("16"), "salsa/01+16");
  return couple;
}

TEST(CoupleClip, SkeletonIsTwoBodiesUnderPrefixes) {
  const Skeleton s = couple_skeleton(kinect25_skeleton());
  ASSERT_EQ(s.size(), 50u);
  EXPECT_NO_THROW(s.validate());
  EXPECT_EQ(s.dancers(), 2u);
  EXPECT_EQ(s.names[0], "A:SpineBase");
  EXPECT_EQ(s.names[25 + 7], "B:HandLeft");
  EXPECT_EQ(s.parents[25 + 1], 25);  // B:SpineMid hangs from B:SpineBase
  EXPECT_TRUE(is_couple(s));
  EXPECT_FALSE(is_couple(kinect25_skeleton()));
  EXPECT_TRUE(body_of_couple(s).same_joints(kinect25_skeleton()));
}

TEST(CoupleClip, DancersComeOutAsTheyWentIn) {
  const Clip a = salsa_dancer("01"), b = salsa_dancer("16");
  const Clip& couple = salsa_couple();
  EXPECT_EQ(couple.frames(), a.frames());
  EXPECT_EQ(dancer_of(couple, 0).positions, a.positions);
  EXPECT_EQ(dancer_of(couple, 1).positions, b.positions);
  EXPECT_EQ(dancer_of(couple, 1).name, "salsa/01+16/B");
  const Clip swapped = swap_dancers(couple);
  EXPECT_EQ(dancer_of(swapped, 0).positions, b.positions);
  EXPECT_EQ(dancer_of(swapped, 1).positions, a.positions);
}

TEST(CoupleClip, MirroringSwapsSidesInBothBodiesAboutOnePlane) {
  const Clip& couple = salsa_couple();
  const Clip mirrored = mirror_clip(couple, mirror_map(couple.skeleton));
  const std::size_t n = 25, hand_left = 7, hand_right = 11;
  for (std::size_t t = 0; t < couple.frames(); t += 17) {
    // Distances between the dancers survive a reflection applied to both at once.
    const auto distance = [&](const Clip& c, std::size_t i, std::size_t j) { return joint_distance(c, t, i, j); };
    EXPECT_NEAR(distance(mirrored, 0, n), distance(couple, 0, n), 1e-5);
    // A's left hand becomes its right; B's too.
    EXPECT_NEAR(distance(mirrored, hand_right, n + hand_right), distance(couple, hand_left, n + hand_left), 1e-5);
    EXPECT_NEAR(distance(mirrored, hand_left, n), distance(couple, hand_right, n), 1e-5);
  }
}

TEST(CoupleClip, OneBodyFormatsRefuseACouple) {
  EXPECT_THROW(clip_to_bvh(salsa_couple()), ParameterError);
  Skeleton s = couple_skeleton(kinect25_skeleton());
  s.rest_offsets.assign(s.size(), Vec3{0, 0.1, 0});
  test::expect_input_error([&] { FrameCodec(Coordinates::Rotations, s, "couple"); }, "couple", "skeleton.parents");
}

TEST(CoupleClip, ThreeRootsAreNotASkeleton) {
  Skeleton s;
  s.names = {"a", "b", "c"};
  s.parents = {-1, -1, -1};
  EXPECT_THROW(s.validate(), std::logic_error);
}

}  // namespace
}  // namespace chor
