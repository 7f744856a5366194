#include <cmath>
#include <filesystem>

#include <gtest/gtest.h>

#include "common/errors.hpp"
#include "motion/bvh.hpp"
#include "test_util.hpp"

namespace chor {
namespace {

// root at the origin with a child 10 units up and a grandchild 5 units along x.
const char* kTwoBones = R"(HIERARCHY
ROOT hip
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT spine
  {
    OFFSET 0 10 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 5 0 0
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.05
0 0 0 0 0 0 0 0 0
100 50 0 90 0 0 0 0 0
)";

std::array<float, 3> position(const Clip& c, std::size_t t, std::size_t j) {
  const float* f = c.frame(t);
  return {f[j * 3], f[j * 3 + 1], f[j * 3 + 2]};
}

void expect_near3(std::array<float, 3> got, std::array<double, 3> want, double tol = 1e-6) {
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(got[k], want[k], tol) << "axis " << k;
}

TEST(Bvh, ParsesHierarchyEndSitesAndChannels) {
  const BvhFile b = parse_bvh(kTwoBones, "two.bvh");
  ASSERT_EQ(b.joints.size(), 3u);
  EXPECT_EQ(b.joints[2].name, "spine_End");
  EXPECT_TRUE(b.joints[2].end_site);
  EXPECT_EQ(b.joints[1].parent, 0);
  EXPECT_EQ(b.joints[1].first_channel, 6u);
  EXPECT_EQ(b.channel_count, 9u);
  EXPECT_EQ(b.frames, 2u);
  EXPECT_DOUBLE_EQ(b.frame_time, 0.05);
}

TEST(Bvh, RestPoseIsTheSumOfOffsets) {
  const Clip c = bvh_to_clip(parse_bvh(kTwoBones, "two.bvh"), {.metres_per_unit = 0.01}, "two.bvh");
  EXPECT_DOUBLE_EQ(c.fps, 20.0);
  expect_near3(position(c, 0, 0), {0, 0, 0});
  expect_near3(position(c, 0, 1), {0, 0.10, 0});
  expect_near3(position(c, 0, 2), {0.05, 0.10, 0});
  EXPECT_NEAR(c.skeleton.rest_offsets[2][0], 0.05, 1e-12);
}

TEST(Bvh, RootRotationAndTranslationMoveChildrenAsByHand) {
  // Frame 2: root at (100, 50, 0) cm, turned 90 degrees about Z: the child's
  // offset (0, 10, 0) becomes (-10, 0, 0), the end site's (5, 0, 0) becomes (0, 5, 0).
  const Clip c = bvh_to_clip(parse_bvh(kTwoBones, "two.bvh"), {.metres_per_unit = 0.01}, "two.bvh");
  expect_near3(position(c, 1, 0), {1.0, 0.5, 0});
  expect_near3(position(c, 1, 1), {0.9, 0.5, 0});
  expect_near3(position(c, 1, 2), {0.9, 0.55, 0});
}

TEST(Bvh, RotationsComposeInTheFileOrder) {
  // "Zrotation Xrotation" with (90, 90): R = Rz(90) Rx(90). The offset (0,0,1)
  // goes to Rx: (0,-1,0), then Rz: (1,0,0). The reverse order would give (0,-1,0).
  const std::string text = R"(HIERARCHY
ROOT a
{
  OFFSET 0 0 0
  CHANNELS 2 Zrotation Xrotation
  End Site
  {
    OFFSET 0 0 1
  }
}
MOTION
Frames: 1
Frame Time: 0.1
90 90
)";
  const Clip c = bvh_to_clip(parse_bvh(text, "order.bvh"), {.metres_per_unit = 1}, "order.bvh");
  expect_near3(position(c, 0, 1), {1, 0, 0});
}

// As Blender's importer (io_anim_bvh) reads them: a joint with position
// channels is where they put it in its parent's frame, its OFFSET only its
// rest pose; an axis without a channel is 0 (issue 29: Mixamo's root has its
// hip height in both, and adding them floated the dancer a hip height up).
TEST(Bvh, PositionChannelsReplaceTheOffsetAsBlendersImporterReadsThem) {
  const std::string text = R"(HIERARCHY
ROOT a
{
  OFFSET 1 90 0
  CHANNELS 4 Xposition Yposition Zposition Yrotation
  JOINT b
  {
    OFFSET 0 2 0
    CHANNELS 4 Xrotation Yposition Xposition Zposition
    JOINT c
    {
      OFFSET 7 8 9
      CHANNELS 1 Yposition
    }
  }
  JOINT d
  {
    OFFSET 0 -10 0
    CHANNELS 1 Xrotation
  }
}
MOTION
Frames: 1
Frame Time: 0.1
2 88 -1 0 0 3 4 5 6 0
)";
  const Clip c = bvh_to_clip(parse_bvh(text, "pos.bvh"), {.metres_per_unit = 1}, "pos.bvh");
  expect_near3(position(c, 0, 0), {2, 88, -1});              // the channels, not 1 + 2, 90 + 88
  expect_near3(position(c, 0, 1), {2 + 4, 88 + 3, -1 + 5});  // the channels, not the offset (0, 2, 0) + them
  expect_near3(position(c, 0, 2), {6, 91 + 6, 4});           // Yposition alone: X and Z are 0, not 7 and 9
  expect_near3(position(c, 0, 3), {2, 78, -1});              // no position channels: the offset
  EXPECT_NEAR(c.skeleton.rest_offsets[0][1], 90, 1e-12) << "the OFFSET stays the rest pose";
}

TEST(Bvh, CrlfAndLfGiveTheSameClipAndLineNumbers) {
  std::string crlf;
  for (const char* p = kTwoBones; *p; ++p) {
    if (*p == '\n') crlf += '\r';
    crlf += *p;
  }
  const Clip a = bvh_to_clip(parse_bvh(kTwoBones, "lf.bvh"), {}, "lf.bvh");
  const Clip b = bvh_to_clip(parse_bvh(crlf, "crlf.bvh"), {}, "crlf.bvh");
  EXPECT_EQ(a.positions, b.positions);
  // A bad value on the last line (line 20) is reported there in both.
  const std::string bad_lf = std::string(kTwoBones).replace(std::string(kTwoBones).rfind("90"), 2, "9x");
  std::string bad_crlf = crlf;
  bad_crlf.replace(crlf.rfind("90"), 2, "9x");
  for (const auto& [text, name] : {std::pair{bad_lf, "lf"}, std::pair{bad_crlf, "crlf"}}) {
    try {
      parse_bvh(text, name);
      ADD_FAILURE() << name << ": bad value accepted";
    } catch (const InputError& e) {
      EXPECT_EQ(e.line(), 20u) << name;
      EXPECT_EQ(e.field(), "frame 2 value 4") << name;
    }
  }
}

TEST(Bvh, FrameRateOverrideReplacesTheHeader) {
  const Clip c = bvh_to_clip(parse_bvh(kTwoBones, "two.bvh"), {.fps_override = 60}, "two.bvh");
  EXPECT_DOUBLE_EQ(c.fps, 60.0);
  EXPECT_DOUBLE_EQ(c.source.fps, 60.0);
  EXPECT_DOUBLE_EQ(c.source.declared_fps, 20.0) << "the source keeps the header's rate";
}

TEST(Bvh, LengthUnits) {
  EXPECT_DOUBLE_EQ(metres_per_unit("cm"), 0.01);
  EXPECT_DOUBLE_EQ(metres_per_unit("in"), 0.0254);
  EXPECT_THROW(metres_per_unit("furlong"), ParameterError);
}

// Every shared CMU dance file imports, and its skeleton stays rigid: each
// bone keeps its rest length in every frame.
TEST(Bvh, EverySharedDanceFileImportsWithRigidBones) {
  namespace fs = std::filesystem;
  std::size_t files = 0;
  for (const auto& entry : fs::recursive_directory_iterator(test::shared_data("cmu-dance"))) {
    if (entry.path().extension() != ".bvh") continue;
    ++files;
    const bool salsa = entry.path().parent_path().filename() == "salsa";
    const Clip c = read_bvh(entry.path(), {.metres_per_unit = 0.01, .fps_override = salsa ? 60.0 : 0.0});
    SCOPED_TRACE(entry.path().string());
    EXPECT_EQ(c.joints(), 43u + 14u) << "1 root + 42 joints + 14 end sites";
    EXPECT_GT(c.frames(), 0u);
    EXPECT_DOUBLE_EQ(c.fps, salsa ? 60.0 : (entry.path().filename() == "standard.bvh" ? 1 / 0.03333 : 1 / 0.00833333));
    double worst = 0;
    for (auto [p, j] : c.skeleton.bones()) {
      const Vec3& o = c.skeleton.rest_offsets[j];
      const double rest = std::sqrt(o[0] * o[0] + o[1] * o[1] + o[2] * o[2]);
      if (rest < 1e-6) continue;  // coincident joints have no direction to keep
      for (std::size_t t = 0; t < c.frames(); ++t)
        worst = std::max(worst, std::abs(joint_distance(c, t, p, j) - rest) / rest);
    }
    EXPECT_LT(worst, 1e-4);
  }
  EXPECT_EQ(files, 40u);
}

TEST(Bvh, CmuRestSkeletonIsInCentimetres) {
  // The README: the hip stands about 85 units above the feet.
  const Clip c = read_bvh(test::shared_data("cmu-dance/standard.bvh"));
  const auto hip = c.skeleton.find("hip"), foot = c.skeleton.find("lFoot");
  ASSERT_TRUE(hip && foot);
  const double hip_height = c.frame(0)[*hip * 3 + 1] - c.frame(0)[*foot * 3 + 1];
  EXPECT_GT(hip_height, 0.70);
  EXPECT_LT(hip_height, 1.00);
}

// Bad input: one clear error naming file, line and field.
struct BadBvh {
  const char* label;
  std::string text;
  std::size_t line;
  std::string field;
  std::string message_part;
};

std::string with(const std::string& from, const std::string& to) {
  std::string s = kTwoBones;
  const auto at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return s.replace(at, from.size(), to);
}

void PrintTo(const BadBvh& b, std::ostream* os) { *os << b.label; }

class BvhBadInput : public ::testing::TestWithParam<BadBvh> {};

TEST_P(BvhBadInput, GivesOneClearError) {
  const BadBvh& c = GetParam();
  try {
    parse_bvh(c.text, "bad.bvh");
    FAIL() << c.label << ": accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "bad.bvh");
    EXPECT_EQ(e.line(), c.line) << e.what();
    EXPECT_EQ(e.field(), c.field) << e.what();
    EXPECT_NE(std::string(e.what()).find(c.message_part), std::string::npos) << e.what();
  }
}

INSTANTIATE_TEST_SUITE_P(
    Cases, BvhBadInput,
    ::testing::Values(
        BadBvh{"empty", "", 0, "", "empty file"},
        BadBvh{"only spaces", " \r\n\n ", 0, "", "empty file"},
        BadBvh{"truncated hierarchy", std::string(kTwoBones).substr(0, 120), 6, "", "truncated"},  // ends in "JOINT spi"
        BadBvh{"truncated motion", std::string(kTwoBones).substr(0, std::string(kTwoBones).size() - 22), 19,
               "Frames", "the file has 1"},
        BadBvh{"too few values", with("100 50 0 90 0 0 0 0 0", "100 50 0 90 0 0 0 0"), 20, "frame 2",
               "has 8 values, the hierarchy declares 9"},
        BadBvh{"too many values", with("100 50 0 90 0 0 0 0 0", "100 50 0 90 0 0 0 0 0 7"), 20, "frame 2",
               "has 10 values"},
        BadBvh{"non-numeric", with("100 50 0 90", "100 abc 0 90"), 20, "frame 2 value 2", "'abc' is not a number"},
        BadBvh{"nan", with("100 50 0 90", "100 nan 0 90"), 20, "frame 2 value 2", "not finite"},
        BadBvh{"inf", with("100 50 0 90", "100 50 -inf 90"), 20, "frame 2 value 3", "not finite"},
        BadBvh{"nan offset", with("OFFSET 0 10 0", "OFFSET 0 NaN 0"), 8, "OFFSET of spine", "not finite"},
        BadBvh{"unknown channel", with("3 Zrotation Xrotation", "3 Zrotation Wrotation"), 9,
               "CHANNELS of spine", "unknown channel 'Wrotation'"},
        BadBvh{"channel count too large", with("CHANNELS 3", "CHANNELS 7"), 9, "CHANNELS count of spine",
               "more than the 6"},
        BadBvh{"channel count short", with("CHANNELS 3 Zrotation Xrotation Yrotation", "CHANNELS 4 Zrotation Xrotation Yrotation"), 10,
               "CHANNELS of spine", "unknown channel 'End'"},
        BadBvh{"duplicate channel", with("3 Zrotation Xrotation", "3 Zrotation Zrotation"), 9,
               "CHANNELS of spine", "listed twice"},
        BadBvh{"more frames than declared", with("Frames: 2", "Frames: 1"), 20, "Frames", "more lines follow"},
        BadBvh{"bad frame time", with("Frame Time: 0.05", "Frame Time: 0"), 18, "Frame Time", "must be positive"},
        BadBvh{"not a bvh", "hello world", 1, "", "expected 'HIERARCHY'"}),
    [](const auto& info) {
      std::string s = info.param.label;
      for (char& ch : s)
        if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
      return s;
    });

TEST(Bvh, MissingFileNamesThePath) {
  try {
    read_bvh("/nonexistent/dance.bvh");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "/nonexistent/dance.bvh");
    EXPECT_NE(std::string(e.what()).find("cannot open"), std::string::npos);
  }
}

}  // namespace
}  // namespace chor
