// Writing BVH (rotations solved from positions) and Kinect v2 CSV: what is
// written reads back as the positions it was written from.
#include <cmath>
#include <numbers>
#include <random>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "common/errors.hpp"
#include "motion/bones.hpp"
#include "motion/bvh.hpp"
#include "motion/import.hpp"
#include "motion/kinect_csv.hpp"
#include "motion/rotation.hpp"
#include "test_util.hpp"

namespace chor {
namespace {

// The distances (metres) between the same joint in the same frame of two
// clips, joints matched by name (a written BVH adds End Sites to leaves).
struct JointErrors {
  double max = 0, mean = 0;
};
JointErrors joint_errors(const Clip& want, const Clip& got) {
  EXPECT_EQ(want.frames(), got.frames());
  JointErrors e;
  std::size_t n = 0;
  for (std::size_t j = 0; j < want.joints(); ++j) {
    const auto g = got.skeleton.find(want.skeleton.names[j]);
    if (!g) {
      ADD_FAILURE() << "joint " << want.skeleton.names[j] << " missing";
      continue;
    }
    for (std::size_t t = 0; t < std::min(want.frames(), got.frames()); ++t, ++n) {
      double d2 = 0;
      for (int k = 0; k < 3; ++k) d2 += std::pow(want.frame(t)[j * 3 + k] - got.frame(t)[*g * 3 + k], 2);
      e.max = std::max(e.max, std::sqrt(d2));
      e.mean += std::sqrt(d2);
    }
  }
  e.mean /= static_cast<double>(std::max<std::size_t>(n, 1));
  return e;
}
double max_joint_error(const Clip& want, const Clip& got) { return joint_errors(want, got).max; }

// Through the text, as another program would read it.
Clip through_bvh_text(const Clip& clip) {
  const std::string text = format_bvh(clip_to_bvh(clip));
  return bvh_to_clip(parse_bvh(text, "written.bvh"), {.metres_per_unit = 0.01}, "written.bvh");
}

// Only the joints of `skeleton`, by name: a written BVH read back, without the End Sites it added.
Clip on_joints(const Clip& clip, const Skeleton& skeleton) {
  Clip out = clip;
  out.skeleton = skeleton;
  out.positions.clear();
  for (std::size_t t = 0; t < clip.frames(); ++t)
    for (const std::string& name : skeleton.names) {
      const float* p = clip.frame(t) + *clip.skeleton.find(name) * 3;
      out.positions.insert(out.positions.end(), p, p + 3);
    }
  return out;
}

const Clip& salsa_kinect25() {
  static const Clip clip = [] {
    ImportOptions o;
    o.fps_in = {parse_fps_override("60")};
    return import_clip(test::shared_data("cmu-dance/salsa/01.bvh"), o);
  }();
  return clip;
}

TEST(BvhRotation, EulerAnglesRebuildTheRotationInBothCmuOrders) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> angle(-3, 3);
  for (const std::array<int, 3> order : {std::array<int, 3>{2, 0, 1}, std::array<int, 3>{2, 1, 0}})
    for (int i = 0; i < 200; ++i) {
      // Every 10th rotation sits at gimbal lock (middle angle +-90 degrees).
      const double middle = i % 10 == 0 ? std::numbers::pi / 2 * (i % 20 ? 1 : -1) : angle(rng) / 2;
      const Mat3 r = multiply(multiply(axis_rotation(order[0], angle(rng)), axis_rotation(order[1], middle)),
                              axis_rotation(order[2], angle(rng)));
      const auto a = euler_angles(r, order);
      const Mat3 back = multiply(multiply(axis_rotation(order[0], a[0]), axis_rotation(order[1], a[1])),
                                 axis_rotation(order[2], a[2]));
      for (int k = 0; k < 9; ++k) ASSERT_NEAR(back[k], r[k], 1e-9) << "rotation " << i;
      // The other solution near a far-off previous frame is the same rotation.
      const auto near = nearest_euler(a, {a[0] + 7, 3 - a[1], a[2] - 9});
      const Mat3 again = multiply(multiply(axis_rotation(order[0], near[0]), axis_rotation(order[1], near[1])),
                                  axis_rotation(order[2], near[2]));
      for (int k = 0; k < 9; ++k) ASSERT_NEAR(again[k], r[k], 1e-9) << "rotation " << i;
    }
}

TEST(BvhRotation, BestFitRecoversARotationAndTheTwistFromThePrior) {
  const Mat3 truth = multiply(axis_rotation(0, 0.7), multiply(axis_rotation(1, -1.2), axis_rotation(2, 2.5)));
  std::vector<VectorPair> pairs;
  for (const Vec3& a : {Vec3{1, 0, 0}, Vec3{0, 2, 0}, Vec3{0.3, 0.3, -1}}) pairs.push_back({a, rotate(truth, a), 1.0});
  const Mat3 fit = best_fit_rotation(pairs, kIdentity3);
  for (int k = 0; k < 9; ++k) EXPECT_NEAR(fit[k], truth[k], 1e-5) << "the faint prior moves it by ~1e-6";
  // Two collinear bones leave the twist about them free: the prior decides it.
  const Mat3 prior = axis_rotation(1, 0.4);
  const Mat3 twist = best_fit_rotation({{{1, 0, 0}, rotate(prior, {1, 0, 0}), 1}, {{2, 0, 0}, rotate(prior, {2, 0, 0}), 1}},
                                       prior);
  for (int k = 0; k < 9; ++k) EXPECT_NEAR(twist[k], prior[k], 1e-9);
}

TEST(BvhWrite, CmuFileRoundTripsWithin1CmPerJoint) {
  const Clip original = read_bvh(test::shared_data("cmu-dance/indian/04.bvh"));
  const BvhFile written = clip_to_bvh(original);
  const std::string text = format_bvh(written);
  EXPECT_EQ(text.rfind("HIERARCHY\nROOT hip\n{\n  OFFSET", 0), 0u);
  EXPECT_NE(text.find("CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation"), std::string::npos);
  EXPECT_NE(text.find("CHANNELS 3 Zrotation Xrotation Yrotation"), std::string::npos);
  EXPECT_NE(text.find(fmt::format("MOTION\nFrames: {}\nFrame Time: ", original.frames())), std::string::npos);
  const Clip back = bvh_to_clip(parse_bvh(text, "written.bvh"), {}, "written.bvh");
  EXPECT_TRUE(back.skeleton.same_joints(original.skeleton)) << "End Sites stay End Sites, joints keep their order";
  EXPECT_NEAR(back.fps, original.fps, 1e-9);
  const double error = max_joint_error(original, back);
  EXPECT_LT(error, 0.01);
  RecordProperty("max_error_m", std::to_string(error));
  std::cout << "CMU indian/04 BVH -> positions -> BVH -> positions: max joint error " << error * 100 << " cm\n";
}

TEST(BvhWrite, ConsistentKinect25PositionsRoundTripWithAndWithoutRestOffsets) {
  // The retargeted joints are means of CMU joints, so bones stretch a little;
  // once written, the positions have the rest offsets' bone lengths exactly.
  const Clip& kinect = salsa_kinect25();
  const Clip rigid = on_joints(through_bvh_text(kinect), kinect.skeleton);
  // Retargeting and resampling (a low-pass on every coordinate) stretch the
  // bones by up to ~8 cm in the fastest frames; the rest is within a millimetre.
  const JointErrors first_pass = joint_errors(kinect, rigid);
  std::cout << "retargeted salsa/01 (Kinect25) -> BVH: joint error mean " << first_pass.mean * 100 << " cm, max "
            << first_pass.max * 100 << " cm\n";
  EXPECT_LT(first_pass.mean, 0.005);
  const double error = max_joint_error(rigid, on_joints(through_bvh_text(rigid), rigid.skeleton));
  EXPECT_LT(error, 0.01);
  // No rest offsets (a Kinect recording): bone lengths are the clip's means.
  Clip bare = rigid;
  bare.skeleton.rest_offsets.clear();
  const Clip back = on_joints(through_bvh_text(bare), bare.skeleton);
  const double bare_error = max_joint_error(bare, back);
  EXPECT_LT(bare_error, 0.01);
  std::cout << "consistent Kinect25 -> BVH -> positions: max joint error " << error * 100 << " cm (rest offsets), "
            << bare_error * 100 << " cm (mean bone lengths)\n";
}

TEST(BvhWrite, BonesKeepTheClipsMedianLengths) {
  // Stretch every bone of one frame of ten: the written skeleton keeps the clip's lengths, and that frame is put back on them.
  Clip stretched = slice_frames(salsa_kinect25(), 0, 10);
  const std::vector<double> lengths = median_bone_lengths(stretched);
  for (std::size_t i = 0; i < stretched.joints() * 3; ++i) stretched.frame(4)[i] *= 1.1f;
  const std::vector<double> medians = median_bone_lengths(stretched);
  const Clip back = on_joints(through_bvh_text(stretched), stretched.skeleton);
  for (auto [p, c] : stretched.skeleton.bones())
    for (std::size_t t = 0; t < back.frames(); ++t) ASSERT_NEAR(joint_distance(back, t, p, c), medians[c], 1e-4);
  // A body a tenth larger in every frame is written a tenth larger: the clip's bones, not its skeleton's rest offsets.
  Clip larger = slice_frames(salsa_kinect25(), 0, 10);
  for (float& v : larger.positions) v *= 1.1f;
  const Clip large_back = on_joints(through_bvh_text(larger), larger.skeleton);
  for (auto [p, c] : larger.skeleton.bones()) EXPECT_NEAR(joint_distance(large_back, 0, p, c), 1.1 * lengths[c], 1e-4);
}

TEST(BvhWrite, WritesFilesAtomically) {
  test::TempDir tmp;
  write_bvh(slice_frames(salsa_kinect25(), 0, 5), tmp.path / "out.bvh");
  const Clip back = read_bvh(tmp.path / "out.bvh");
  EXPECT_EQ(back.frames(), 5u);
  EXPECT_TRUE(back.skeleton.find("HandTipLeft_End")) << "leaves get End Sites";
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(tmp.path), {}), 1) << "no temporary file left";
}

TEST(KinectCsvWrite, RoundTripsPositionsStatesAndRateExactly) {
  const Clip original = read_kinect_csv(test::shared_data("kinect-v2/Ges01_wavehand.csv"));
  const Clip back = parse_kinect_csv(format_kinect_csv(original), "written.csv");
  EXPECT_EQ(back.positions, original.positions);
  EXPECT_EQ(back.confidence, original.confidence);
  EXPECT_NEAR(back.fps, original.fps, 1e-6 * original.fps);
}

TEST(KinectCsvWrite, MarksClipsWithoutStatesTrackedAndRefusesOtherSkeletons) {
  Clip generated = slice_frames(salsa_kinect25(), 0, 3);
  generated.confidence.clear();
  const Clip back = parse_kinect_csv(format_kinect_csv(generated), "written.csv");
  EXPECT_EQ(back.confidence, std::vector<std::uint8_t>(3 * 25, static_cast<std::uint8_t>(Tracking::Tracked)));
  EXPECT_NEAR(back.fps, 30, 1e-4) << "whole ticks: 333333, 666667, ...";
  EXPECT_THROW(format_kinect_csv(read_bvh(test::shared_data("cmu-dance/standard.bvh"))), ParameterError);
}

}  // namespace
}  // namespace chor
