// Bone lengths and holding frames to them (generation's --hold-bones).
#include <cmath>

#include <gtest/gtest.h>

#include "motion/bones.hpp"
#include "motion/skeleton.hpp"

namespace chor {
namespace {

// A chain root -> a -> b listed child first (as Kinect's order may be).
Skeleton chain() {
  Skeleton s;
  s.names = {"b", "root", "a"};
  s.parents = {2, -1, 1};
  return s;
}

TEST(Bones, ParentsComeFirstWhateverTheListedOrder) {
  EXPECT_EQ(parents_first(chain()), (std::vector<int>{1, 2, 0}));
  const std::vector<int> kinect = parents_first(kinect25_skeleton());
  ASSERT_EQ(kinect.size(), 25u);
  std::vector<int> position(25);
  for (int i = 0; i < 25; ++i) position[kinect[i]] = i;
  for (int j = 0; j < 25; ++j)
    if (kinect25_skeleton().parents[j] >= 0) {
      EXPECT_LT(position[kinect25_skeleton().parents[j]], position[j]);
    }
}

TEST(Bones, LengthsAndTheirMedianOverFrames) {
  Clip clip;
  clip.skeleton = chain();
  // b, root, a per frame; bone a is 1, 2, 3 long over the frames; bone b is 0.5.
  for (float len : {1.f, 3.f, 2.f}) {
    const float frame[9] = {len + 0.5f, 0, 0, 0, 0, 0, len, 0, 0};
    clip.positions.insert(clip.positions.end(), frame, frame + 9);
  }
  const std::vector<double> first = bone_lengths(clip.skeleton, clip.positions.data());
  EXPECT_DOUBLE_EQ(first[1], 0.0);
  EXPECT_NEAR(first[2], 1.0, 1e-6);
  EXPECT_NEAR(first[0], 0.5, 1e-6);
  const std::vector<double> median = median_bone_lengths(clip);
  EXPECT_NEAR(median[2], 2.0, 1e-6);
  EXPECT_NEAR(median[0], 0.5, 1e-6);
}

TEST(Bones, HoldingKeepsTheRootAndEachBonesDirection) {
  const BoneHolder holder(chain(), {0.5, 0.0, 1.0});
  // root at (1, 1, 1); a stretched to 3 along x; b bent up from a's drifted position by 2.
  float frame[9] = {4, 3, 1, 1, 1, 1, 4, 1, 1};
  holder.hold(frame, nullptr);
  EXPECT_FLOAT_EQ(frame[3], 1);  // the root stays
  EXPECT_FLOAT_EQ(frame[4], 1);
  EXPECT_FLOAT_EQ(frame[6], 2);  // a: 1 along +x from the root
  EXPECT_FLOAT_EQ(frame[7], 1);
  EXPECT_FLOAT_EQ(frame[0], 2);  // b: 0.5 along +y (its direction from the unmoved a) from the moved a
  EXPECT_FLOAT_EQ(frame[1], 1.5);
  const std::vector<double> after = bone_lengths(chain(), frame);
  EXPECT_NEAR(after[2], 1.0, 1e-6);
  EXPECT_NEAR(after[0], 0.5, 1e-6);
}

TEST(Bones, AZeroLengthBoneKeepsThePreviousDirection) {
  const BoneHolder holder(chain(), {0.5, 0.0, 1.0});
  const float previous[9] = {0, 1.5, -1, 0, 0, 0, 0, 0, -1};  // a along -z, b along +y
  float frame[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};                // everything collapsed onto the root
  holder.hold(frame, previous);
  EXPECT_FLOAT_EQ(frame[8], -1);    // a: 1 along -z, as before
  EXPECT_FLOAT_EQ(frame[1], 0.5);   // b: 0.5 along +y from a
  EXPECT_FLOAT_EQ(frame[2], -1);
}

}  // namespace
}  // namespace chor
