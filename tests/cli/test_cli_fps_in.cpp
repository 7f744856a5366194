// --fps-in is for files whose header can lie, BVH and Kinect CSV: a chor clip
// (.json/.npy) states its own rate and keeps it under a bare --fps-in N in
// every verb (motion/import.hpp, fps_override_for); a PATTERN=N that names a
// chor clip of another rate is refused (exit 2), one of its own rate accepted.
#include <filesystem>
#include <string>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "common/errors.hpp"
#include "motion/import.hpp"
#include "render/render_util.hpp"
#include "test_util.hpp"

namespace chor {
namespace {

namespace fs = std::filesystem;
using test::run_chor;

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

const std::string kModel = std::string(CHOR_SOURCE_DIR) + "/models/cmu-dance";

// chor render CLIP --fps-in 60: the clip's 60 frames stay 2 s at its 30 fps (they were 1 s at 60).
TEST(FpsIn, ABareRateLeavesAChorClipsRateToRender) {
  test::TempDir tmp;
  const fs::path clip = test::saved_clip(tmp.path, 30, 2);  // 60 frames, 2 s at 30 fps
  const auto r = run_chor(fmt::format("render {} --fps-in 60 --sheet 4 --size 160x120 -o {}", clip.string(),
                                      (tmp.path / "sheet.png").string()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(contains(r.output, "60 frames (2.00 s at 30 fps)")) << r.output;
}

// chor generate --prime CLIP --fps-in 60: the 2-s prime is 60 frames at the model's 30 fps (it was 30).
TEST(FpsIn, ABareRateLeavesAChorClipPrimesRateToGenerate) {
  test::TempDir tmp;
  const fs::path clip = test::saved_clip(tmp.path, 30, 2);
  const auto r = run_chor(fmt::format("generate --model {} --prime {} --fps-in 60 --frames 5 --format npy -o {}",
                                      kModel, clip.string(), (tmp.path / "out").string()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(contains(r.output, "-> 60 frames at 30 fps")) << r.output;
}

TEST(FpsIn, APatternThatContradictsAChorClipsRateIsRefusedNamingIt) {
  test::TempDir tmp;
  const fs::path clip = test::saved_clip(tmp.path, 30, 2);
  const std::string png = (tmp.path / "sheet.png").string();
  const auto bad = run_chor(fmt::format("render {} --fps-in wave=60 --sheet 4 --size 160x120 -o {}", clip.string(), png));
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
  EXPECT_TRUE(contains(bad.output, "--fps-in wave=60")) << bad.output;
  EXPECT_TRUE(contains(bad.output, clip.string())) << bad.output;
  EXPECT_TRUE(contains(bad.output, "at 30 fps")) << bad.output;
  EXPECT_FALSE(fs::exists(png));
  const auto generate = run_chor(fmt::format("generate --model {} --prime {} --fps-in wave=60 --frames 5 -o {}", kModel,
                                             clip.string(), (tmp.path / "out").string()));
  EXPECT_EQ(generate.exit_code, 2) << generate.output;
  EXPECT_TRUE(contains(generate.output, "--fps-in wave=60")) << generate.output;
  const auto same = run_chor(fmt::format("render {} --fps-in wave=30 --sheet 4 --size 160x120 -o {}", clip.string(), png));
  EXPECT_EQ(same.exit_code, 0) << same.output;
  EXPECT_TRUE(contains(same.output, "60 frames (2.00 s at 30 fps)")) << same.output;
}

// The one rule, as every verb reads a file: a bare rate for BVH and CSV, never for a chor clip.
TEST(FpsIn, TheRuleAppliesABareRateToBvhAndCsvOnly) {
  ImportOptions o;
  o.fps_in = {parse_fps_override("60")};
  EXPECT_EQ(fps_override_for("a/take.bvh", o), 60);
  EXPECT_EQ(fps_override_for("a/take.csv", o), 60);
  EXPECT_EQ(fps_override_for("a/take.json", o, 30), 0);
  EXPECT_EQ(fps_override_for("a/take.npy", o, 30), 0);
  o.fps_in.push_back(parse_fps_override("take=30"));  // the last match wins
  EXPECT_EQ(fps_override_for("a/take.bvh", o), 30);
  EXPECT_EQ(fps_override_for("a/take.json", o, 30), 0);
  EXPECT_THROW(fps_override_for("a/take.json", o, 25), ParameterError);
  EXPECT_EQ(fps_override_for("a/other.json", o, 25), 0) << "a bare rate passes a clip by";
}

}  // namespace
}  // namespace chor
