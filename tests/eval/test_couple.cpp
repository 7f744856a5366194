// The couple's figures on couples whose answers are known (one figure twice,
// apart or in one place) and on the real salsa couples of the shared data.
#include <gtest/gtest.h>

#include "eval/couple.hpp"
#include "motion/import.hpp"
#include "test_util.hpp"

namespace chor::eval {
namespace {

Clip wave_hand() { return read_motion_file(test::shared_data("kinect-v2/Ges01_wavehand.csv")); }

Clip shifted(Clip c, double dx) {
  for (std::size_t i = 0; i < c.positions.size(); i += 3) c.positions[i] += static_cast<float>(dx);
  return c;
}

Clip salsa(const std::string& take) {
  ImportOptions o;
  o.fps_in.push_back({"", 60});  // the salsa headers say 120; the takes are 60 fps
  return import_clip(test::shared_data("cmu-dance/salsa/" + take + ".bvh"), o);
}

TEST(CoupleStats, OneFigureTwiceTwoMetresApart) {
  const Clip a = wave_hand(), b = shifted(a, 2.0);
  const CoupleStats s = couple_stats(a, b, "pair");
  EXPECT_EQ(s.frames, a.frames());
  EXPECT_NEAR(s.root_distance_median, 2.0, 1e-5);
  EXPECT_NEAR(s.root_distance_p5, 2.0, 1e-5);
  EXPECT_NEAR(s.root_distance_p95, 2.0, 1e-5);
  EXPECT_NEAR(s.velocity_coupling, 1.0, 1e-6) << "the same steps, side by side";
  EXPECT_EQ(s.interpenetration, 0.0);
  EXPECT_GT(s.closest_joint_p5, 0.5);
  EXPECT_LT(s.closest_joint_median, 2.0);
}

TEST(CoupleStats, OneFigureTwiceInOnePlaceInterpenetratesEveryFrame) {
  const Clip a = wave_hand();
  const CoupleStats s = couple_stats(a, a, "pair");
  EXPECT_EQ(s.root_distance_median, 0.0);
  EXPECT_EQ(s.interpenetration, 1.0);
  EXPECT_EQ(s.closest_joint_median, 0.0);
}

TEST(CoupleStats, RealSalsaCouplesStayCloseAndMoveTogether) {
  // Files NN and NN+15 are the two partners of one take.
  const CoupleStats couple = couple_stats(salsa("01"), salsa("16"), "salsa 01+16");
  const CoupleStats strangers = couple_stats(salsa("01"), salsa("17"), "salsa 01+17");
  const CoupleStats couple2 = couple_stats(salsa("02"), salsa("17"), "salsa 02+17");
  const CoupleStats strangers2 = couple_stats(salsa("02"), salsa("18"), "salsa 02+18");
  std::printf("salsa 02+17 coupling %.2f, 02+18 %.2f\n", couple2.velocity_coupling, strangers2.velocity_coupling);
  std::printf("salsa 01+16: roots %.2f m (%.2f-%.2f), coupling %.2f, interpenetration %.3f, closest %.2f m\n",
              couple.root_distance_median, couple.root_distance_p5, couple.root_distance_p95,
              couple.velocity_coupling, couple.interpenetration, couple.closest_joint_median);
  std::printf("salsa 01+17: roots %.2f m, coupling %.2f\n", strangers.root_distance_median,
              strangers.velocity_coupling);
  EXPECT_GT(couple.root_distance_p5, 0.2);
  EXPECT_LT(couple.root_distance_p95, 2.5);  // 01+16 measured 0.52-2.09 m (5th-95th percentile)
  // Partners move and pause together more than dancers of two takes do (measured 0.32 against 0.19 and -0.01).
  EXPECT_GT(couple.velocity_coupling, strangers.velocity_coupling);
  EXPECT_GT(couple2.velocity_coupling, strangers2.velocity_coupling);
  EXPECT_LT(couple.closest_joint_median, 0.5) << "partners hold hands or come near";
}

TEST(CoupleStats, RefusesACoupleAtTwoRates) {
  Clip a = wave_hand(), b = shifted(a, 1.0);
  b.fps = 60;
  test::expect_input_error([&] { couple_stats(a, b, "pair"); }, "pair", "fps");
}

}  // namespace
}  // namespace chor::eval
