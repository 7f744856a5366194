// Issue 29: every recording stands on the floor, wherever its exporter put
// the hip height (Mixamo: the root's OFFSET and its channels; Reallusion: the
// OFFSET alone), and a couple stands on one floor.
#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "exporter_bvh.hpp"
#include "motion/coordinates.hpp"
#include "motion/couple_import.hpp"
#include "motion/floor.hpp"
#include "motion/foot_plant.hpp"
#include "motion/import.hpp"
#include "test_util.hpp"

namespace chor {
namespace {

namespace fs = std::filesystem;

constexpr double kFeetToleranceM = 0.02;  // the issue's: feet within 2 cm of the floor

ImportOptions kept_heights() {
  ImportOptions o;
  o.keep_height = true;
  return o;
}

double root_height(const Clip& c, std::size_t t) { return c.frame(t)[3 * root_joint(c.skeleton) + 1]; }

TEST(Floor, IsThe5thPercentileOfTheLowestFootJointPerFrame) {
  Clip c;
  c.skeleton.names = {"hips", "LeftFoot", "RightToe"};
  c.skeleton.parents = {-1, 0, 0};
  // 20 frames: RightToe at 0.01 k (odd k: 0.3 higher), always under LeftFoot
  // (0.5 + 0.01 k); the hips at 1. The lowest per frame sorted: 0, 0.02, ...
  // so the 5th percentile is 0.95 of the way from 0 to 0.02.
  for (int k = 0; k < 20; ++k)
    for (float v : {0.f, 1.f, 0.f, 0.f, 0.5f + 0.01f * k, 0.f, 0.f, 0.01f * k + (k % 2 ? 0.3f : 0.f), 0.f})
      c.positions.push_back(v);
  const double want = 0.95 * 0.02;
  ASSERT_TRUE(floor_height(c).has_value());
  EXPECT_NEAR(*floor_height(c), want, 1e-6);
  const std::optional<double> moved = stand_on_floor(c);
  ASSERT_TRUE(moved.has_value());
  EXPECT_NEAR(*moved, -want, 1e-6);
  EXPECT_NEAR(*c.source.floor_shift_m, -want, 1e-6);
  EXPECT_NEAR(c.frame(0)[1], 1 - want, 1e-6) << "every joint moves, the hips too";
  EXPECT_NEAR(*floor_height(c), 0, 1e-6);
}

TEST(Floor, ADancerWithoutFootJointsStaysWhereItIs) {
  const test::TempDir tmp;
  const fs::path file = tmp.file("arm.bvh", R"(HIERARCHY
ROOT shoulder
{
  OFFSET 0 0 0
  CHANNELS 3 Xposition Yposition Zposition
  JOINT elbow
  {
    OFFSET 30 0 0
    CHANNELS 0
  }
}
MOTION
Frames: 2
Frame Time: 0.1
0 150 0
0 151 0
)");
  const Clip c = read_motion_file(file);
  EXPECT_FALSE(c.source.floor_shift_m.has_value());
  EXPECT_NEAR(c.frame(0)[1], 1.5, 1e-6) << "heights as in the file";
}

// Mixamo puts the hip height in the root's OFFSET and in its channels.
// Read as Blender reads it (the channels are the root's position) it stands
// on the floor already; chor added the two and floated it a hip height up.
TEST(Floor, AMixamoStyleFileImportsWithItsFeetOnTheFloor) {
  const test::TempDir tmp;
  const fs::path file = tmp.file("mixamo.bvh", test::exporter_bvh({.root_offset_y = 99.79, .channel_y = 87}));
  const Clip own = read_motion_file(file, kept_heights());
  EXPECT_NEAR(root_height(own, 0), test::kExporterHipHeightCm / 100, 0.005) << "the channels, not OFFSET + channels";
  ASSERT_TRUE(floor_height(own).has_value());
  EXPECT_NEAR(*floor_height(own), 0, kFeetToleranceM) << "the file's own feet are on its floor";
  const Clip imported = import_clip(file, {});
  ASSERT_EQ(imported.joints(), 25u) << "onto Kinect25 by the Mixamo names";
  EXPECT_NEAR(*floor_height(imported), 0, kFeetToleranceM);
  EXPECT_NEAR(*floor_height(read_motion_file(file)), 0, 1e-6);
}

// Reallusion puts it in the OFFSET alone: Blender's rule leaves that dancer a
// hip height under the floor, so the floor comes from its feet.
TEST(Floor, AReallusionStyleFileImportsWithItsFeetOnTheFloor) {
  const test::TempDir tmp;
  const fs::path file = tmp.file("cc.bvh", test::exporter_bvh({.root_offset_y = 87, .channel_y = 0}));
  EXPECT_LT(*floor_height(read_motion_file(file, kept_heights())), -0.8) << "its own heights, as Blender reads them";
  const Clip c = read_motion_file(file);
  ASSERT_TRUE(c.source.floor_shift_m.has_value());
  EXPECT_NEAR(*c.source.floor_shift_m, 0.87, 0.03);
  EXPECT_NEAR(*floor_height(import_clip(file, {})), 0, kFeetToleranceM);
}

TEST(Floor, AFileLiftedAMetreImportsAsTheUnliftedOne) {
  const test::TempDir tmp;
  const fs::path low = tmp.file("low.bvh", test::exporter_bvh({.channel_y = 87}));
  const fs::path high = tmp.file("high.bvh", test::exporter_bvh({.channel_y = 187}));
  const Clip a = import_clip(low, {}), b = import_clip(high, {});
  ASSERT_EQ(a.positions.size(), b.positions.size());
  double worst = 0;
  for (std::size_t i = 0; i < a.positions.size(); ++i) worst = std::max(worst, std::abs(double(a.positions[i]) - b.positions[i]));
  EXPECT_LT(worst, 1e-5) << "metres";
  EXPECT_NEAR(*b.source.floor_shift_m - *a.source.floor_shift_m, -1.0, 1e-5);
  // --keep-height keeps the metre.
  const Clip kept = import_clip(high, kept_heights());
  EXPECT_NEAR(*floor_height(kept), *floor_height(import_clip(low, kept_heights())) + 1, 1e-5);
  EXPECT_FALSE(kept.source.floor_shift_m.has_value());
}

// A couple stands on one floor, found from both dancers' feet: a dancer 5 cm
// above the other (on a step, in heels) stays 5 cm above it.
TEST(Floor, ACoupleIsMovedByOneAmount) {
  const test::TempDir tmp;
  const fs::path a = tmp.file("01.bvh", test::exporter_bvh({.channel_y = 187}));
  const fs::path b = tmp.file("16.bvh", test::exporter_bvh({.channel_y = 192}));
  const Clip couple = import_couple({a, b}, {}, "01+16");
  ASSERT_EQ(couple.joints(), 50u);
  const Clip alone_a = import_clip(a, {});
  const std::optional<std::size_t> foot_a = couple.skeleton.find("A:FootLeft"), foot_b = couple.skeleton.find("B:FootLeft");
  ASSERT_TRUE(foot_a && foot_b);
  for (std::size_t t = 0; t < couple.frames(); t += 10)
    EXPECT_NEAR(couple.frame(t)[3 * *foot_b + 1] - couple.frame(t)[3 * *foot_a + 1], 0.05, 1e-5) << "frame " << t;
  EXPECT_NEAR(*floor_height(couple), 0, 0.005) << "the lower dancer's floor is the couple's";
  ASSERT_TRUE(couple.source.floor_shift_m && alone_a.source.floor_shift_m);
  EXPECT_NEAR(*couple.source.floor_shift_m, *alone_a.source.floor_shift_m, 1e-5);
}

// chor import reports a move over 2 cm in its table; --keep-height keeps the file's heights.
TEST(Floor, ImportReportsTheMoveAndKeepHeightKeepsTheFile) {
  const test::TempDir tmp;
  fs::create_directories(tmp.path / "in");
  tmp.file("in/lifted.bvh", test::exporter_bvh({.channel_y = 187}));
  const auto r = test::run_chor(fmt::format("import {} -o {}", (tmp.path / "in").string(), (tmp.path / "c").string()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("stood on the floor: y -0.9"), std::string::npos) << r.output;
  const auto kept = test::run_chor(
      fmt::format("import {} -o {} --keep-height", (tmp.path / "in").string(), (tmp.path / "k").string()));
  ASSERT_EQ(kept.exit_code, 0) << kept.output;
  EXPECT_EQ(kept.output.find("stood on the floor"), std::string::npos) << kept.output;
  const auto info = test::run_chor(fmt::format("info {}", (tmp.path / "k").string()));
  EXPECT_NE(info.output.find("y [0.9"), std::string::npos) << info.output;
}

}  // namespace
}  // namespace chor
