// The measures of movement on synthetic clips whose answers are known.
#include <cmath>
#include <functional>

#include <gtest/gtest.h>

#include "eval/evaluate.hpp"
#include "eval/metrics.hpp"
#include "synthetic_clip.hpp"

namespace chor::eval {
namespace {

// hip -> knee -> FootLeft, standing up along Y: bones of 0.5 and 0.4 m.
Skeleton leg() { return {{"hip", "knee", "FootLeft"}, {-1, 0, 1}, {}}; }

using Pose = std::function<std::array<Vec3, 3>(double seconds)>;

constexpr double kFps = 30;

Clip clip_of(const Pose& pose, double seconds) { return test::sampled_clip("leg", leg(), kFps, seconds, pose); }

// The leg turning about Y and walking along X: rigid, and always moving.
std::array<Vec3, 3> turning_leg(double s, double stretch = 0) {
  const double a = 1.3 * s, x = 0.4 * s;
  const Vec3 hip{x, 0.9, 0};
  const Vec3 knee{x + 0.5 * std::sin(a) * 0.6, 0.9 - 0.5 * 0.8, 0.5 * std::cos(a) * 0.6};
  const double l = 0.4 + stretch;
  return {hip, knee, Vec3{knee[0], knee[1] - l, knee[2]}};
}

// The leg standing straight (its foot on the floor at y = 0), every joint moved by offset(s).
Pose standing_moved(std::function<Vec3(double)> offset) {
  return [=](double s) {
    const Vec3 o = offset(s);
    return std::array<Vec3, 3>{Vec3{o[0], 0.9 + o[1], o[2]}, Vec3{o[0], 0.4 + o[1], o[2]}, o};
  };
}

// Every joint moving at (vx, 0, vz) m/s from a standing pose.
Pose drifting(double vx, double vz) {
  return standing_moved([=](double s) { return Vec3{vx * s, 0, vz * s}; });
}

TEST(EvalMetrics, PercentileInterpolatesBetweenOrderStatistics) {
  EXPECT_DOUBLE_EQ(percentile({3, 1, 2}, 0.5), 2);
  EXPECT_DOUBLE_EQ(percentile({0, 10}, 0.95), 9.5);
  EXPECT_DOUBLE_EQ(percentile({4}, 0.05), 4);
  EXPECT_TRUE(std::isnan(percentile({}, 0.5)));
}

TEST(EvalMetrics, ARigidSkeletonHasNoBoneDeviation) {
  const std::vector<Clip> train = {clip_of([](double s) { return turning_leg(s); }, 4)};
  const auto reference = reference_bone_lengths(train);
  ASSERT_EQ(reference.size(), 2u);
  EXPECT_NEAR(reference[0], 0.5, 1e-6);
  EXPECT_NEAR(reference[1], 0.4, 1e-6);
  const std::vector<Clip> other = {clip_of([](double s) { return turning_leg(s + 7); }, 3)};
  const BoneDeviation d = bone_deviation(other, reference);
  EXPECT_LT(d.mean_m, 1e-6);
  EXPECT_LT(d.p95_m, 1e-6);
  EXPECT_LT(d.mean_percent, 1e-4);
}

TEST(EvalMetrics, AStretchedBoneGivesTheExactDeviation) {
  const std::vector<Clip> train = {clip_of([](double s) { return turning_leg(s); }, 4)};
  const auto reference = reference_bone_lengths(train);
  // The shin 10 cm too long in every frame: half the bone-frames are off by 0.1 m.
  const std::vector<Clip> stretched = {clip_of([](double s) { return turning_leg(s, 0.1); }, 20)};
  const BoneDeviation d = bone_deviation(stretched, reference, 10);
  EXPECT_NEAR(d.mean_m, 0.05, 1e-6);
  EXPECT_NEAR(d.p95_m, 0.1, 1e-6);
  EXPECT_NEAR(d.mean_percent, (0 + 25.0) / 2, 1e-4);
  ASSERT_EQ(d.over_time_m.size(), 2u);
  EXPECT_NEAR(d.over_time_m[0], 0.05, 1e-6);
  EXPECT_NEAR(d.over_time_m[1], 0.05, 1e-6);
  // A shin that grows 1 cm a second: the second 10 s are 10 cm worse on it (5 cm over both bones).
  const std::vector<Clip> growing = {clip_of([](double s) { return turning_leg(s, 0.01 * s); }, 20)};
  const BoneDeviation g = bone_deviation(growing, reference, 10);
  ASSERT_EQ(g.over_time_m.size(), 2u);
  EXPECT_NEAR(g.over_time_m[1] - g.over_time_m[0], 0.05, 1e-4);
}

TEST(EvalMetrics, AStillClipHasNoEnergyAndIsFrozen) {
  const std::vector<Clip> still = {clip_of(drifting(0, 0), 5)};
  EXPECT_DOUBLE_EQ(mean_joint_speed(still), 0);
  const Energy e = motion_energy(still, 0.01);
  EXPECT_DOUBLE_EQ(e.mean_mps, 0);
  EXPECT_DOUBLE_EQ(e.min_window_mps, 0);
  EXPECT_DOUBLE_EQ(e.frozen_fraction, 1);
  EXPECT_EQ(e.windows, 5u);
  EXPECT_DOUBLE_EQ(mean_jerk(still), 0);
}

TEST(EvalMetrics, ConstantVelocityHasZeroJerkAndItsSpeedAsEnergy) {
  const std::vector<Clip> moving = {clip_of(drifting(0.3, 0.4), 3)};  // 0.5 m/s
  const Energy e = motion_energy(moving, 0.1);
  EXPECT_NEAR(e.mean_mps, 0.5, 1e-4);
  EXPECT_NEAR(e.min_window_mps, 0.5, 1e-4);
  EXPECT_DOUBLE_EQ(e.frozen_fraction, 0);
  ASSERT_EQ(e.over_time_mps.size(), 3u);
  for (double v : e.over_time_mps) EXPECT_NEAR(v, 0.5, 1e-4);
  EXPECT_LT(mean_jerk(moving), 0.05) << "float rounding of positions only (x 27000 at 30 fps)";
  // x = a t^3 / 6 has jerk a: the third difference of a cubic is exact.
  const std::vector<Clip> cubic = {clip_of(standing_moved([](double s) {
                                             return Vec3{2.0 * s * s * s / 6, 0, 0};
                                           }),
                                           2)};
  EXPECT_NEAR(mean_jerk(cubic), 2.0, 0.05);
}

TEST(EvalMetrics, FootJointsAreFoundByName) {
  EXPECT_EQ(foot_joints(kinect25_skeleton()), (std::vector<int>{14, 15, 18, 19}));  // Ankle/Foot Left/Right
  const Skeleton cmu{{"hip", "lShin", "lFoot", "lFoot_End", "rToeBase", "chest"}, {-1, 0, 1, 2, 0, 0}, {}};
  EXPECT_EQ(foot_joints(cmu), (std::vector<int>{2, 3, 4}));
  EXPECT_EQ(foot_joints(leg()), (std::vector<int>{2}));
}

TEST(EvalMetrics, AFootSlidingOnTheFloorSkatesALiftedOneDoesNot) {
  const std::vector<Clip> standing = {clip_of(drifting(0, 0), 2)};
  const FootContact floor = floor_contact(standing, foot_joints(leg()));
  ASSERT_EQ(floor.floor_m.size(), 1u);
  EXPECT_NEAR(floor.floor_m[0], 0, 1e-9);
  const std::vector<Clip> sliding = {clip_of(drifting(1.0, 0), 2)};  // the foot at floor height, 1 m/s
  const FootSkating s = foot_skating(sliding, floor);
  EXPECT_DOUBLE_EQ(s.fraction, 1);
  EXPECT_DOUBLE_EQ(s.contact_fraction, 1);
  const std::vector<Clip> lifted = {clip_of(standing_moved([](double s) { return Vec3{s, 0.3, 0}; }), 2)};  // 30 cm up
  const FootSkating l = foot_skating(lifted, floor);
  EXPECT_DOUBLE_EQ(l.fraction, 0);
  EXPECT_DOUBLE_EQ(l.contact_fraction, 0);
  const FootSkating planted = foot_skating(standing, floor);
  EXPECT_DOUBLE_EQ(planted.fraction, 0);
  EXPECT_DOUBLE_EQ(planted.contact_fraction, 1);
  const std::vector<Clip> shuffling = {clip_of(drifting(0.2, 0), 2)};  // below the 0.5 m/s slide threshold
  EXPECT_DOUBLE_EQ(foot_skating(shuffling, floor).fraction, 0);
}

TEST(EvalMetrics, IdenticalVariationsHaveNoDiversity) {
  const std::vector<Clip> same = {clip_of([](double s) { return turning_leg(s); }, 3),
                                  clip_of([](double s) { return turning_leg(s); }, 3)};
  const auto d = diversity({ClipSet(same)});
  ASSERT_TRUE(d);
  EXPECT_EQ(d->pairs, 1u);
  EXPECT_DOUBLE_EQ(d->mean_m, 0);
  const std::vector<Clip> apart = {clip_of(drifting(0, 0), 3), clip_of(standing_moved([](double) {
                                                                         return Vec3{0.2, 0, 0};
                                                                       }),
                                                                       3)};
  EXPECT_NEAR(diversity({ClipSet(apart)})->mean_m, 0.2, 1e-6);
  const std::vector<Clip> one = {apart[0]};
  EXPECT_FALSE(diversity({ClipSet(one)})) << "a single variation has no pair";
}

TEST(EvalMetrics, ACopyOfATrainingWindowHasNoNovelty) {
  auto dance = [](double s) {
    auto pose = turning_leg(s);
    pose[2][0] += 0.2 * std::sin(5 * s);  // the shin swings: no two windows alike
    return pose;
  };
  const std::vector<Clip> train = {clip_of(dance, 10)};
  const NoveltyIndex index = novelty_index(train);
  EXPECT_EQ(index.window, 30u);
  EXPECT_EQ(index.values, 6u * 3 * 3) << "every 5th frame of 30, 3 joints";
  EXPECT_GT(index.count(), 40u);
  // Frames 50-80 of the training clip, anywhere on the floor: root-relative, a copy.
  Clip copy = slice_frames(train[0], 50, 80);
  for (std::size_t i = 0; i < copy.positions.size(); i += 3) copy.positions[i + 2] += 3.0f;
  const auto n = novelty(std::vector<Clip>{copy}, index);
  ASSERT_TRUE(n);
  EXPECT_EQ(n->queries, 1u);
  EXPECT_LT(n->min_m, 1e-6);
  const std::vector<Clip> other = {clip_of(drifting(0.5, 0), 3)};  // a straight leg: no training pose
  const auto far = novelty(other, index);
  ASSERT_TRUE(far);
  EXPECT_EQ(far->queries, 3u);
  EXPECT_GT(far->min_m, 0.05);
  const std::vector<Clip> short_clip = {slice_frames(train[0], 0, 20)};
  EXPECT_FALSE(novelty(short_clip, index)) << "shorter than a window";
}

TEST(EvalMetrics, NoveltyWorkIsBounded) {
  const std::vector<Clip> train = {clip_of([](double s) { return turning_leg(s); }, 60)};
  const NoveltyIndex index = novelty_index(train, {.max_reference = 50, .max_queries = 7});
  EXPECT_LE(index.count(), 50u);
  EXPECT_GE(index.count(), 40u);
  const auto n = novelty(train, index);
  ASSERT_TRUE(n);
  EXPECT_EQ(n->queries, 7u);
}

TEST(EvalMetrics, ConstantVelocityContinuesTheLastStep) {
  const Clip prime = clip_of(drifting(0.3, 0), 1);
  const Clip c = constant_velocity_continuation(prime, 30);
  ASSERT_EQ(c.frames(), 30u);
  // 1 s on from the prime's last frame at 0.3 m/s (the prime ends at 29/30 s).
  EXPECT_NEAR(c.frame(29)[0], 0.3 * (29.0 / 30 + 1.0), 1e-5);
  EXPECT_NEAR(c.frame(0)[1], 0.9, 1e-6);
  const std::vector<Clip> set = {c};
  EXPECT_NEAR(mean_joint_speed(set), 0.3, 1e-4);
}

}  // namespace
}  // namespace chor::eval
