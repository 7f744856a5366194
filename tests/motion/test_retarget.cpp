#include <cmath>

#include <gtest/gtest.h>

#include "common/errors.hpp"
#include "motion/bvh.hpp"
#include "motion/import.hpp"
#include "motion/joint_conventions.hpp"
#include "motion/retarget.hpp"
#include "test_util.hpp"

namespace chor {
namespace {

std::size_t joint(const Skeleton& s, const char* name) {
  const auto j = s.find(name);
  EXPECT_TRUE(j) << name;
  return j.value_or(0);
}

const JointMap& cmu_map() {
  static const JointMap map = kinect25_map_for(read_bvh(test::shared_data("cmu-dance/standard.bvh")).skeleton, "cmu").map;
  return map;
}

double mean_distance(const Clip& c, const char* a, const char* b) {
  const int ja = static_cast<int>(joint(c.skeleton, a)), jb = static_cast<int>(joint(c.skeleton, b));
  double sum = 0;
  for (std::size_t t = 0; t < c.frames(); ++t) sum += joint_distance(c, t, ja, jb);
  return sum / static_cast<double>(c.frames());
}

TEST(Retarget, CmuSkeletonOnKinect25HasHumanProportions) {
  const Clip cmu = read_bvh(test::shared_data("cmu-dance/standard.bvh"));
  const Clip k = retarget(cmu, kinect25_skeleton(), cmu_map());
  ASSERT_EQ(k.joints(), 25u);
  ASSERT_EQ(k.frames(), cmu.frames());
  // Standing height: from the feet to the head, in metres after unit conversion.
  const float* f = k.frame(0);
  const double head = f[joint(k.skeleton, "Head") * 3 + 1];
  const double feet = std::min(f[joint(k.skeleton, "FootLeft") * 3 + 1], f[joint(k.skeleton, "FootRight") * 3 + 1]);
  EXPECT_GT(head - feet, 1.4);
  EXPECT_LT(head - feet, 2.1);
}

TEST(Retarget, LeftAndRightLimbsAreEqualOverARealDance) {
  Clip dance = read_bvh(test::shared_data("cmu-dance/salsa/01.bvh"), {.fps_override = 60});
  const Clip k = retarget(dance, kinect25_skeleton(), cmu_map());
  const std::vector<std::pair<const char*, const char*>> limbs = {
      {"Shoulder", "Elbow"}, {"Elbow", "Wrist"}, {"Wrist", "Hand"}, {"Hip", "Knee"}, {"Knee", "Ankle"},
      {"Ankle", "Foot"}};
  for (const auto& [a, b] : limbs) {
    const double left = mean_distance(k, (std::string(a) + "Left").c_str(), (std::string(b) + "Left").c_str());
    const double right = mean_distance(k, (std::string(a) + "Right").c_str(), (std::string(b) + "Right").c_str());
    EXPECT_GT(left, 0.03) << a << "-" << b;
    EXPECT_NEAR(left / right, 1.0, 0.05) << a << "-" << b << ": " << left << " vs " << right;
  }
  // Upper arm and thigh are of human length (metres).
  EXPECT_NEAR(mean_distance(k, "ShoulderLeft", "ElbowLeft"), 0.28, 0.08);
  EXPECT_NEAR(mean_distance(k, "HipLeft", "KneeLeft"), 0.40, 0.10);
}

TEST(Retarget, TargetJointIsTheMeanOfItsSources) {
  const Clip cmu = read_bvh(test::shared_data("cmu-dance/standard.bvh"));
  const Clip k = retarget(cmu, kinect25_skeleton(), cmu_map());
  const std::size_t l = joint(cmu.skeleton, "lCollar"), r = joint(cmu.skeleton, "rCollar");
  const std::size_t s = joint(k.skeleton, "SpineShoulder");
  for (int axis = 0; axis < 3; ++axis)
    EXPECT_NEAR(k.frame(1)[s * 3 + axis], 0.5 * (cmu.frame(1)[l * 3 + axis] + cmu.frame(1)[r * 3 + axis]), 1e-6);
  // Rest offsets follow the Kinect tree: SpineBase's child SpineMid sits above it.
  EXPECT_GT(k.skeleton.rest_offsets[joint(k.skeleton, "SpineMid")][1], 0.1);
}

TEST(Retarget, JointMapFromJsonAndItsErrors) {
  const Clip cmu = read_bvh(test::shared_data("cmu-dance/standard.bvh"));
  Skeleton two;
  two.names = {"Pelvis", "Top"};
  two.parents = {-1, 0};
  const JointMap map = parse_joint_map(R"({"Pelvis": "hip", "Top": ["leftEye", "rightEye"]})", "map.json");
  const Clip out = retarget(cmu, two, map);
  EXPECT_EQ(out.joints(), 2u);
  EXPECT_GT(out.frame(0)[4] - out.frame(0)[1], 0.5) << "the eyes are well above the hip";

  EXPECT_THROW(parse_joint_map("{not json", "bad.json"), InputError);
  EXPECT_THROW(parse_joint_map(R"({"Pelvis": 3})", "bad.json"), InputError);
  try {
    retarget(cmu, two, parse_joint_map(R"({"Pelvis": "hip", "Top": "noSuchJoint"})", "map.json"));
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "noSuchJoint");
  }
  try {
    retarget(cmu, two, parse_joint_map(R"({"Pelvis": "hip"})", "map.json"));
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "map.json");
    EXPECT_EQ(e.field(), "Top");
  }
}

}  // namespace
}  // namespace chor
