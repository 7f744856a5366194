// Planted feet (motion/foot_plant.hpp): foot joints on the floor through a
// step stay where they stood, the leg bent to reach them, on a real salsa
// recording's body.
#include <cmath>

#include <gtest/gtest.h>

#include "motion/foot_plant.hpp"
#include "motion/import.hpp"
#include "tiny_run.hpp"

namespace chor {
namespace {

const Clip& recording() {
  static const Clip clip = slice_frames(import_clip(test::salsa("01.bvh"), test::salsa_options()), 0, 300);
  return clip;
}

// Kinect25's legs: hip, knee, ankle, foot.
constexpr int kLeft[4] = {12, 13, 14, 15}, kRight[4] = {16, 17, 18, 19};

// Frame t of the recording with each foot's joints `lift` metres above their floor.
std::vector<float> frame_with_feet(const FootPlant& plant, std::size_t t, double lift_left, double lift_right) {
  const Clip& c = recording();
  std::vector<float> f(c.frame(t), c.frame(t) + 3 * c.joints());
  for (std::size_t i = 0; i < plant.joints().size(); ++i)
    f[3 * plant.joints()[i] + 1] = static_cast<float>(plant.ground_m()[i] + (i < 2 ? lift_left : lift_right));
  return f;
}

std::vector<float> slid(std::vector<float> f, float dx, float dz) {
  for (std::size_t v = 0; v < f.size(); v += 3) f[v] += dx, f[v + 2] += dz;
  return f;
}

double distance(const std::vector<float>& f, int a, int b) {
  return std::hypot(f[3 * a] - f[3 * b], f[3 * a + 1] - f[3 * b + 1], f[3 * a + 2] - f[3 * b + 2]);
}

double floor_distance(const std::vector<float>& f, const std::vector<float>& g, int j) {
  return std::hypot(f[3 * j] - g[3 * j], f[3 * j + 2] - g[3 * j + 2]);
}

void expect_same_bones(const std::vector<float>& f, const std::vector<float>& g, const int (&leg)[4]) {
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(distance(f, leg[k], leg[k + 1]), distance(g, leg[k], leg[k + 1]), 1e-4) << k;
}

TEST(FootPlant, TheFeetAndTheirGroundComeFromTheReference) {
  FootPlant plant(recording());
  EXPECT_EQ(plant.joints(), (std::vector<int>{14, 15, 18, 19}));  // Ankle/Foot Left/Right on Kinect25
  EXPECT_EQ(plant.floor_m(), plant.ground_m());
  for (double ground : plant.ground_m()) {
    EXPECT_GT(ground, -0.05);
    EXPECT_LT(ground, 0.2);
  }
  EXPECT_THROW(FootPlant(slice_frames(recording(), 0, 0)), std::invalid_argument);
  EXPECT_THROW(FootPlant(recording(), 0), std::invalid_argument);
}

// A body whose feet sink under the ground (or float above it) is moved back
// onto it by as much as its own floor, over the latest frames, is off it.
TEST(FootPlant, ABodyThatSinksIsRaisedBackOntoTheGround) {
  for (const double off : {-0.03, 0.05}) {
    FootPlant plant(recording());
    const std::vector<double> ground = plant.ground_m();
    const std::vector<float> shifted = frame_with_feet(plant, 50, off, off);
    std::vector<float> out;
    for (int t = 0; t < 300; ++t) {  // the window full of them, then the lift eased to its end
      out = shifted;
      plant.plant(shifted.data(), out.data());
    }
    for (std::size_t i = 0; i < ground.size(); ++i) {
      EXPECT_NEAR(plant.floor_m()[i], ground[i] + off, 1e-6) << i;  // the body's own floor, as it came
      EXPECT_EQ(plant.ground_m()[i], ground[i]) << i;                // the ground stays
    }
    EXPECT_NEAR(plant.lift_m(), -off, 1e-4);
    for (std::size_t v = 0; v < out.size(); ++v)  // every joint moved up or down, none over the floor
      EXPECT_NEAR(out[v], shifted[v] - (v % 3 == 1 ? off : 0), 1e-4) << v;
  }
}

// A floor holds from below: a pose with one foot 4 cm under the ground and the
// other 2 cm above it rises by 4 cm, so no foot stays under the ground (by
// the mean, 1 cm, the low foot stayed 3 cm under).
TEST(FootPlant, NoFootStaysUnderTheGround) {
  FootPlant plant(recording());
  const std::vector<float> uneven = frame_with_feet(plant, 50, -0.04, 0.02);
  std::vector<float> out;
  for (int t = 0; t < 300; ++t) {
    out = uneven;
    plant.plant(uneven.data(), out.data());
  }
  EXPECT_NEAR(plant.lift_m(), 0.04, 1e-4);
  for (std::size_t i = 0; i < plant.joints().size(); ++i)
    EXPECT_GE(out[3 * plant.joints()[i] + 1], plant.ground_m()[i] - 1e-4) << i;
}

TEST(FootPlant, FeetOnTheFloorStayAndTheLegsBendToThem) {
  FootPlant plant(recording());
  const std::vector<float> before = frame_with_feet(plant, 10, 0.01, 0.01);
  const std::vector<float> moved = slid(before, 0.05f, -0.03f);  // the whole body slid 6 cm
  std::vector<float> after = moved;
  EXPECT_TRUE(plant.plant(before.data(), after.data()));
  for (int j : plant.joints()) {
    EXPECT_NEAR(floor_distance(after, before, j), 0, 1e-5) << j;
    EXPECT_FLOAT_EQ(after[3 * j + 1], moved[3 * j + 1] + static_cast<float>(plant.lift_m())) << j;
  }
  expect_same_bones(after, moved, kLeft);
  expect_same_bones(after, moved, kRight);
  for (std::size_t j = 0; j < recording().joints(); ++j) {  // the body above the knees went where it slid
    const int joint = static_cast<int>(j);
    if (joint == 13 || joint == 17 ||
        std::find(plant.joints().begin(), plant.joints().end(), joint) != plant.joints().end())
      continue;
    for (int k = 0; k < 3; ++k)
      EXPECT_FLOAT_EQ(after[3 * j + k], moved[3 * j + k] + (k == 1 ? static_cast<float>(plant.lift_m()) : 0.f)) << j;
  }
}

TEST(FootPlant, OnlyAFootOnTheFloorThroughTheStepStays) {
  FootPlant plant(recording());
  // The left foot on the floor, the right lifted: the right goes with the body.
  const std::vector<float> before = frame_with_feet(plant, 20, 0.01, 0.2);
  const std::vector<float> moved = slid(before, 0.04f, 0.f);
  std::vector<float> after = moved;
  EXPECT_TRUE(plant.plant(before.data(), after.data()));
  EXPECT_NEAR(floor_distance(after, before, kLeft[2]), 0, 1e-5);
  for (int j : kRight) EXPECT_EQ(floor_distance(after, moved, j), 0) << j;
  // Landing (off the floor in the frame before) or in the air, nothing moves.
  const std::vector<float> high = frame_with_feet(plant, 30, 0.1, 0.1);
  std::vector<float> landing = slid(frame_with_feet(plant, 30, 0.0, 0.0), 0.1f, 0.f);
  const std::vector<float> unchanged = landing;
  EXPECT_FALSE(plant.plant(high.data(), landing.data()));
  EXPECT_EQ(landing, unchanged);
}

// Within 5 cm of the ground a foot is on it (a short prime's ground lies under
// its dancer's floor); 6 cm up it swings.
TEST(FootPlant, AFootWithinFiveCentimetresOfTheGroundIsOnIt) {
  EXPECT_DOUBLE_EQ(FootPlant::kFloorMargin, 0.05);
  FootPlant plant(recording());
  const std::vector<float> before = frame_with_feet(plant, 20, 0.045, 0.06);
  std::vector<float> after = slid(before, 0.04f, 0.f);
  const std::vector<float> moved = after;
  EXPECT_TRUE(plant.plant(before.data(), after.data()));
  EXPECT_NEAR(floor_distance(after, before, kLeft[2]), 0, 1e-5);
  for (int j : kRight) EXPECT_EQ(floor_distance(after, moved, j), 0) << j;
}

TEST(FootPlant, AFootOutOfTheLegsReachComesAsNearAsItReaches) {
  FootPlant plant(recording());
  const std::vector<float> before = frame_with_feet(plant, 40, 0.01, 0.01);
  const std::vector<float> moved = slid(before, 2.f, 0.f);  // two metres: no leg reaches back
  std::vector<float> after = moved;
  plant.plant(before.data(), after.data());
  expect_same_bones(after, moved, kLeft);
  const double reach = distance(moved, kLeft[0], kLeft[1]) + distance(moved, kLeft[1], kLeft[2]);
  EXPECT_NEAR(distance(after, kLeft[0], kLeft[2]), reach, 1e-3);  // the leg straight
  EXPECT_LT(floor_distance(after, before, kLeft[2]), floor_distance(moved, before, kLeft[2]) - 0.3);
}

}  // namespace
}  // namespace chor
