// The classifier two-sample test on sets whose verdict is known: a clip
// against itself (chance), against itself lifted by 10 cm (only the root path
// sees it), and constant velocity against real dance (told apart at once).
#include <gtest/gtest.h>

#include "eval/classifier.hpp"
#include "eval/evaluate.hpp"
#include "motion/import.hpp"
#include "test_util.hpp"

namespace chor::eval {
namespace {

Clip salsa(const std::string& take) {
  ImportOptions o;
  o.fps_in.push_back({"", 60});  // the salsa headers say 120; the takes are 60 fps
  return import_clip(test::shared_data("cmu-dance/salsa/" + take + ".bvh"), o);
}

Clip lifted(Clip c, double dy) {
  for (std::size_t i = 1; i < c.positions.size(); i += 3) c.positions[i] += static_cast<float>(dy);
  return c;
}

double group(const TwoSampleTest& t, FeatureGroup g) { return t.group_accuracy[static_cast<std::size_t>(g)]; }

TEST(Classifier, FeaturesHoldEveryGroup) {
  const std::vector<Clip> clips = {salsa("01")};
  const ClassifierWindows f = classifier_windows(clips);
  const std::size_t joints = clips[0].joints();
  // 2-s windows every 1 s.
  EXPECT_EQ(f.windows(), (clips[0].frames() - 60) / 30 + 1);
  EXPECT_EQ(f.groups[0].size(), joints * 6);  // pose: mean and std of each axis
  for (std::size_t g = 1; g <= 3; ++g) EXPECT_EQ(f.groups[g].size(), joints * 2);
  EXPECT_EQ(f.groups[4].size(), 8u);  // root height, horizontal speed, turning: mean and std; the feet's lowest, mean
  EXPECT_EQ(f.dims, joints * 12 + 8);
}

TEST(Classifier, AClipAgainstItselfIsChance) {
  const std::vector<Clip> a = {salsa("01")};
  const auto t = two_sample_test(a, a);
  ASSERT_TRUE(t);
  EXPECT_EQ(t->windows, t->windows_a);
  EXPECT_NEAR(t->accuracy, 0.5, 0.1);
  for (std::size_t g = 0; g < kFeatureGroups; ++g) EXPECT_NEAR(t->group_accuracy[g], 0.5, 0.1) << g;
}

TEST(Classifier, LiftedTenCentimetresOnlyTheRootPathSeesIt) {
  // Three takes: in one the dancer goes down to the floor for a few seconds, which a fold must learn around.
  std::vector<Clip> a, b;
  for (const char* take : {"01", "02", "03"}) {
    a.push_back(salsa(take));
    b.push_back(lifted(a.back(), 0.10));
  }
  const auto t = two_sample_test(a, b);
  ASSERT_TRUE(t);
  EXPECT_GT(group(*t, FeatureGroup::RootPath), 0.95);
  EXPECT_GT(t->accuracy, 0.9) << "all groups together hold the root path";
  // Root-relative pose and the derivatives do not move when the whole body does.
  for (FeatureGroup g : {FeatureGroup::Pose, FeatureGroup::Speed, FeatureGroup::Acceleration, FeatureGroup::Jerk})
    EXPECT_NEAR(group(*t, g), 0.5, 0.1) << feature_group_name(g);
}

TEST(Classifier, ConstantVelocityIsToldFromDanceAtOnce) {
  std::vector<Clip> real, drift;
  for (const char* take : {"01", "02", "03"}) {
    real.push_back(salsa(take));
    drift.push_back(constant_velocity_continuation(slice_frames(real.back(), 0, 60), real.back().frames()));
  }
  const auto t = two_sample_test(real, drift);
  ASSERT_TRUE(t);
  EXPECT_GT(t->accuracy, 0.98);  // 1.000 on these three takes
  EXPECT_GT(group(*t, FeatureGroup::Acceleration), 0.95);
  EXPECT_GT(group(*t, FeatureGroup::Jerk), 0.95);
}

TEST(Classifier, BalancedSeededAndTooFewWindowsIsNone) {
  const Clip dance = salsa("01");
  const std::vector<Clip> long_set = {dance}, short_set = {slice_frames(dance, 0, 30 * 20)};
  const auto t = two_sample_test(long_set, short_set);
  ASSERT_TRUE(t);
  EXPECT_EQ(t->windows, t->windows_b);
  EXPECT_EQ(t->windows_b, 19u);
  const auto again = two_sample_test(long_set, short_set);
  EXPECT_EQ(again->accuracy, t->accuracy) << "the same seed, the same verdict";
  const std::vector<Clip> tiny = {slice_frames(dance, 0, 30 * 5)};  // 4 windows: fewer than 5 folds
  EXPECT_FALSE(two_sample_test(long_set, tiny));
}

TEST(Classifier, SeparableRowsAreLearnedAndNoiseIsNot) {
  // One informative column, one of noise: 40 rows a class.
  std::vector<double> x;
  std::vector<int> y;
  for (int i = 0; i < 80; ++i) {
    const int label = i % 2;
    x.push_back(label ? 1.0 + 0.01 * i : -1.0 - 0.01 * i);
    x.push_back(std::sin(i * 12.9898) * 43758.5453 - std::floor(std::sin(i * 12.9898) * 43758.5453));
    y.push_back(label);
  }
  EXPECT_DOUBLE_EQ(cross_validated_accuracy(x, 2, y, {0}), 1.0);
  EXPECT_NEAR(cross_validated_accuracy(x, 2, y, {1}), 0.5, 0.2);
  EXPECT_THROW(cross_validated_accuracy({1, 2, 3, 4, 5}, 1, {1, 1, 1, 1, 1}, {0}), std::invalid_argument);
}

}  // namespace
}  // namespace chor::eval
