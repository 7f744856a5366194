// The quality benchmark: per-minute figures of synthetic motion whose answer
// is known, and the targets' verdicts on constructed numbers.
#include <cmath>

#include <gtest/gtest.h>

#include "eval/quality.hpp"
#include "synthetic_clip.hpp"

namespace chor::eval {
namespace {

// hip -> knee -> FootLeft, standing straight with the foot on the floor.
Skeleton leg() { return {{"hip", "knee", "FootLeft"}, {-1, 0, 1}, {}}; }

constexpr double kFps = 30, kPi = 3.14159265358979323846;

// Drifts along X at 0.05 m/s in minutes 1 and 3; in minute 2 stands where it
// got to and swings along X by 0.1 m at 1 Hz: mean speed a w 2/pi = 0.4 m/s,
// mean jerk a w^3 2/pi = 15.8 m/s^3 (whole periods). Positions stay within a
// few metres, so float rounding adds well under 0.1 m/s^3 of jerk.
double x_at(double s) {
  const double drift = 0.05, a = 0.1, w = 2 * kPi;
  if (s < 60) return drift * s;
  if (s < 120) return drift * 60 + a * std::sin(w * (s - 60));
  return drift * 60 + drift * (s - 120);
}

Clip minute_two_differs(double seconds) {
  return test::sampled_clip("leg", leg(), kFps, seconds, [](double s) {
    const double x = x_at(s);
    return std::array<Vec3, 3>{Vec3{x, 0.9, 0}, Vec3{x, 0.4, 0}, Vec3{x, 0, 0}};
  });
}

TEST(EvalQuality, PerMinuteFiguresShowTheChangeInItsMinute) {
  const std::vector<Clip> clips = {minute_two_differs(150)};  // 2.5 minutes: the last one partial
  const ClipSet set(clips);
  const RigidPairs rigid = rigid_pairs(set);
  const FootContact feet = floor_contact(set, foot_joints(leg()));
  const NoveltyIndex index = novelty_index(set);
  const MinuteReference ref{rigid, 0.01, feet, index, nullptr};
  const std::vector<MinuteFigures> minutes = over_minutes(set, ref);
  ASSERT_EQ(minutes.size(), 3u);
  const double swing_speed = 0.1 * 2 * kPi * 2 / kPi, swing_jerk = 0.1 * std::pow(2 * kPi, 3) * 2 / kPi;
  for (int k : {0, 2}) {
    EXPECT_EQ(minutes[k].minute, k + 1);
    EXPECT_NEAR(minutes[k].figures.speed_mps, 0.05, 1e-4) << "minute " << k + 1;
    EXPECT_LT(minutes[k].figures.jerk_mps3, 0.1) << "minute " << k + 1 << ": constant velocity";
  }
  EXPECT_NEAR(minutes[1].figures.speed_mps, swing_speed, 0.02 * swing_speed);
  EXPECT_NEAR(minutes[1].figures.jerk_mps3, swing_jerk, 0.03 * swing_jerk);
  EXPECT_NEAR(minutes[0].seconds, 60, 1e-9);
  EXPECT_NEAR(minutes[2].seconds, 30, 1e-9) << "the last minute counts with the frames it has";
  for (const MinuteFigures& m : minutes) {
    EXPECT_EQ(m.clips, 1u);
    EXPECT_EQ(m.figures.frozen_s, 0) << "minute " << m.minute << " moves in every second";
    EXPECT_LT(m.figures.stretch_cm, 1e-3) << "a rigid leg";
    EXPECT_TRUE(std::isnan(m.figures.fid_k)) << "no SMPL reference";
    EXPECT_EQ(m.windows, 0u);
  }
  // The whole clip measured at once agrees with the minutes' mean where they are equal in length.
  const QualityFigures all = quality_figures(set, ref);
  EXPECT_NEAR(all.speed_mps, (0.05 * 60 + swing_speed * 60 + 0.05 * 30) / 150, 0.01);
}

TEST(EvalQuality, BoundsHoldAndRankTheWorst) {
  const Bound at_most{-INFINITY, 2};
  EXPECT_TRUE(at_most.holds(2));
  EXPECT_FALSE(at_most.holds(2.1));
  EXPECT_FALSE(at_most.holds(NAN));
  EXPECT_FALSE((Bound{-INFINITY, 2, true}).holds(2)) << "strict: equal does not beat";
  EXPECT_FALSE((Bound{-INFINITY, NAN}).holds(1)) << "an unknown end holds nothing";
  EXPECT_LT(at_most.excess(1.9), 0);
  EXPECT_GT(at_most.excess(3), at_most.excess(2.5));
  const Bound band{0.7, 1.5};
  EXPECT_NEAR(band.excess(0.35), 0.5, 1e-12) << "half below the low end";
  EXPECT_NEAR(band.excess(3), 1, 1e-12) << "twice the high end";
}

MinuteFigures minute(int m, double stretch, double speed, double fid_k) {
  MinuteFigures f;
  f.minute = m;
  f.figures = {stretch, speed, 0, 0, 150, 0.05, 0.2, fid_k, 5};
  return f;
}

const TargetCheck& find(const std::vector<TargetCheck>& all, const std::string& label) {
  for (const TargetCheck& t : all)
    if (t.label == label) return t;
  throw std::logic_error("no target " + label);
}

TEST(EvalQuality, TargetsSayMetOrNotOnConstructedNumbers) {
  // Real: stretch 1 cm, speed 1 m/s, jerk 100, skating 5 %, novelty 0.1 m.
  const QualityFigures real{1, 1, 0, 0, 100, 0.05, 0.1, 40, 20};
  MethodQuality model{"model", "MDN model", {1.9, 1.2, 0, 0, 150, 0.05, 0.09, 9, 5}, {}};
  model.minutes = {minute(1, 1.5, 0.8, 9), minute(2, 2.5, 1.4, 9), minute(3, 1.0, 0.65, 10)};
  MethodQuality mse{"mse_baseline", "MSE LSTM", {0, 0, 0, 0, 0, 0, 0, 10, 6}, {}};
  mse.minutes = {minute(1, 0, 0, 10), minute(2, 0, 0, 10), minute(3, 0, 0, 10)};
  for (MinuteFigures& m : mse.minutes) m.figures.fid_g = 6;
  const std::vector<TargetCheck> t = quality_targets(model, real, &mse, nullptr);
  ASSERT_EQ(t.size(), 10u);

  const TargetCheck& stretch = find(t, "rigid-body stretch");
  EXPECT_TRUE(stretch.overall_met) << "1.9 <= 2 x 1";
  EXPECT_FALSE(stretch.met) << "minute 2 stretches 2.5 cm";
  EXPECT_EQ(stretch.minutes_met, 2u);
  EXPECT_EQ(stretch.worst_minute, 2);
  EXPECT_DOUBLE_EQ(stretch.worst_value, 2.5);
  EXPECT_DOUBLE_EQ(stretch.bound.hi, 2);

  const TargetCheck& speed = find(t, "mean joint speed");
  EXPECT_FALSE(speed.met) << "minute 3 is below 0.7x";
  EXPECT_EQ(speed.worst_minute, 3);
  EXPECT_EQ(speed.minutes_met, 2u);

  EXPECT_TRUE(find(t, "frozen seconds").met);
  const TargetCheck& jerk = find(t, "jerk");
  EXPECT_TRUE(jerk.met) << "150 <= 2 x 100 everywhere";
  EXPECT_EQ(jerk.minutes_met, 3u);
  EXPECT_TRUE(find(t, "foot skating").met) << "equal to real's: within 1.5x";
  EXPECT_FALSE(find(t, "novelty (to nearest training 1 s)").overall_met) << "0.09 m is nearer the training dance";
  EXPECT_TRUE(find(t, "novelty (to nearest training 1 s)").minutes_met == 3u) << "each minute's 0.2 m is new enough";

  const TargetCheck& fid_k = find(t, "FID_k vs the MSE LSTM");
  EXPECT_TRUE(fid_k.measured);
  EXPECT_TRUE(fid_k.overall_met) << "9 < 10";
  EXPECT_FALSE(fid_k.met) << "minute 3 ties the MSE LSTM: not beaten";
  EXPECT_EQ(fid_k.worst_minute, 3);
  EXPECT_TRUE(find(t, "FID_g vs the MSE LSTM").met) << "5 < 6 in every minute";
  const TargetCheck& paper = find(t, "FID_k vs the paper's setup");
  EXPECT_FALSE(paper.measured);
  EXPECT_FALSE(paper.met);
  EXPECT_NE(paper.note.find("--paper"), std::string::npos) << paper.note;
  EXPECT_TRUE(to_json(paper)["met"].is_null()) << "not measured is neither met nor failed";
  EXPECT_EQ(to_json(stretch)["met"], false);
  EXPECT_EQ(to_json(stretch)["worst_minute"], 2);
}

}  // namespace
}  // namespace chor::eval
