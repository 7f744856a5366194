// Blender's own readers against chor's forward kinematics: a BVH that chor
// generate wrote, imported by Blender's BVH importer, and the FBX that
// scripts/bvh-to-fbx.sh makes of it through Blender's FBX exporter, imported
// back by Blender's FBX importer, put every joint of every frame where
// read_bvh does, within 1 mm; so does a BVH as Mixamo exports it (a root
// OFFSET beside position channels). Blender runs headless (tests/blender/
// joint_positions.py dumps its bones' world positions). Without Blender these
// tests skip, saying so; CI sets CHOR_REQUIRE_BLENDER=1, which fails them instead.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <iostream>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/atomic_file.hpp"
#include "motion/bvh.hpp"
#include "exporter_bvh.hpp"
#include "test_util.hpp"
#include "tiny_run.hpp"

namespace chor {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr int kFrames = 60;             // two seconds at the tiny model's 30 fps: each Blender start costs seconds
constexpr double kToleranceM = 0.001;   // 1 mm
constexpr double kMetresPerUnit = 0.01;  // chor writes BVH in centimetres

// The Blender to run: $CHOR_BLENDER, else blender on PATH; "" when neither.
std::string blender_binary() {
  const char* env = std::getenv("CHOR_BLENDER");
  const std::string name = env && *env ? env : "blender";
  const auto r = test::run_shell("command -v " + name);
  return r.exit_code == 0 ? name : "";
}

bool blender_required() {
  const char* env = std::getenv("CHOR_REQUIRE_BLENDER");
  return env && std::string(env) == "1";
}

// Blender's view of FILE: every bone's head and tail, every keyed frame.
json blender_positions(const std::string& blender, const fs::path& file, const fs::path& out) {
  const fs::path script = fs::path(CHOR_SOURCE_DIR) / "tests/blender/joint_positions.py";
  const auto r =
      test::run_shell(fmt::format("{} -b --factory-startup -noaudio --python-exit-code 1 --python {} -- {} {} {}",
                                  blender, script.string(), file.string(), kMetresPerUnit, out.string()));
  if (r.exit_code != 0) {
    ADD_FAILURE() << "Blender failed on " << file << ":\n" << r.output;
    return json::object();
  }
  return json::parse(read_file(out));
}

// How an end site reaches Blender: BVH import draws it as its parent bone's
// tail; the FBX exporter's leaf bone (add_leaf_bones) has it as its head.
enum class EndSites { ParentTail, LeafBoneHead };

// Where Blender has joint j of the BVH at dumped frame t.
std::array<double, 3> blender_joint(const json& dump, const BvhFile& bvh, std::size_t j, std::size_t t,
                                    EndSites end_sites) {
  const BvhJoint& joint = bvh.joints[j];
  const json* bone = nullptr;
  if (!joint.end_site) bone = &dump["heads"][joint.name];
  else if (end_sites == EndSites::ParentTail) bone = &dump["tails"][bvh.joints[joint.parent].name];
  else bone = &dump["heads"][bvh.joints[joint.parent].name + "_end"];
  return (*bone)[t].get<std::array<double, 3>>();
}

// The largest distance (metres) between chor's and Blender's joints, over every
// frame and joint; a failure naming the first joint and frame beyond 1 mm.
double max_difference(const fs::path& bvh_path, const json& dump, EndSites end_sites) {
  const BvhFile bvh = parse_bvh(read_file(bvh_path), bvh_path.string());
  const Clip chor = read_bvh(bvh_path, {.metres_per_unit = kMetresPerUnit});
  EXPECT_EQ(dump.value("frames", 0), static_cast<int>(chor.frames())) << "Blender keyed another number of frames";
  const std::size_t frames = std::min<std::size_t>(dump.value("frames", 0), chor.frames());
  double worst = 0;
  bool reported = false;
  for (std::size_t t = 0; t < frames; ++t)
    for (std::size_t j = 0; j < chor.joints(); ++j) {
      const auto b = blender_joint(dump, bvh, j, t, end_sites);
      const float* c = chor.frame(t) + 3 * j;
      const double d = std::hypot(b[0] - c[0], b[1] - c[1], b[2] - c[2]);
      worst = std::max(worst, d);
      if (d > kToleranceM && !reported) {
        ADD_FAILURE() << fmt::format("joint {} frame {}: Blender ({:.4f} {:.4f} {:.4f}), chor ({:.4f} {:.4f} {:.4f})",
                                     chor.skeleton.names[j], t, b[0], b[1], b[2], c[0], c[1], c[2]);
        reported = true;
      }
    }
  return worst;
}

struct Blender : ::testing::Test {
  // A tiny model's generated BVH: chor's writer on a generated skeleton.
  static void SetUpTestSuite() {
    tmp = new test::TempDir;
    const fs::path run = test::train_tiny_run(tmp->path, false);
    const auto r =
        test::run_chor(fmt::format("generate --model {} --prime {}:0-200 --fps-in 60 --frames {} --seed 2 "
                                   "--format bvh -q -o {}",
                                   run.string(), test::salsa("02.bvh"), kFrames, (tmp->path / "gen").string()));
    ASSERT_EQ(r.exit_code, 0) << r.output;
    bvh = tmp->path / "gen" / "02-var1.bvh";
  }
  static void TearDownTestSuite() { delete tmp; }
  void SetUp() override {
    blender = blender_binary();
    if (blender.empty() && blender_required()) FAIL() << "CHOR_REQUIRE_BLENDER=1 but Blender is missing";
    if (blender.empty()) GTEST_SKIP() << "Blender not found: apt-get install blender (or set CHOR_BLENDER)";
    ASSERT_TRUE(fs::exists(bvh)) << "chor generate wrote no BVH";
  }
  std::string blender;
  static inline test::TempDir* tmp = nullptr;
  static inline fs::path bvh;
};

TEST_F(Blender, ImportsChorsGeneratedBvhWithChorsJointPositions) {
  const json dump = blender_positions(blender, bvh, tmp->path / "bvh.json");
  ASSERT_TRUE(dump.contains("heads"));
  EXPECT_EQ(dump["first_frame"], 1) << "Blender keys a BVH's first frame at frame 1";
  const double worst = max_difference(bvh, dump, EndSites::ParentTail);
  std::cout << fmt::format("Blender's BVH import vs chor: largest joint difference {:.4f} mm\n", worst * 1000);
}

TEST_F(Blender, FbxFromBvhToFbxHasChorsJointPositions) {
  const fs::path fbx = tmp->path / "dance.fbx";
  const auto r = test::run_shell(fmt::format("CHOR_BLENDER={} {}/scripts/bvh-to-fbx.sh {} {}", blender, CHOR_SOURCE_DIR,
                                             bvh.string(), fbx.string()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const json dump = blender_positions(blender, fbx, tmp->path / "fbx.json");
  ASSERT_TRUE(dump.contains("heads"));
  // The FBX has frame 0 at time 0, which Blender's FBX importer keys at frame 1.
  EXPECT_EQ(dump["first_frame"], 1);
  const double worst = max_difference(bvh, dump, EndSites::LeafBoneHead);
  std::cout << fmt::format("bvh-to-fbx.sh, FBX import vs chor: largest joint difference {:.4f} mm\n", worst * 1000);
}

// Issue 29: a root with an OFFSET and position channels that both hold the
// hip height (a Mixamo export), and a joint with a Yposition channel alone.
// Blender's importer takes the channels as the joint's position and the
// OFFSET as its rest pose only; chor's reader puts every joint where it does.
TEST_F(Blender, ReadsARootsOffsetAndPositionChannelsAsBlendersImporterDoes) {
  const fs::path file = tmp->file("mixamo.bvh", test::exporter_bvh({.root_offset_y = 99.79,
                                                                      .channel_y = 87,
                                                                      .frames = 30,
                                                                      .partial_position_channels = true}));
  const json dump = blender_positions(blender, file, tmp->path / "mixamo.json");
  ASSERT_TRUE(dump.contains("heads"));
  const double worst = max_difference(file, dump, EndSites::ParentTail);
  const Clip chor = read_bvh(file, {.metres_per_unit = kMetresPerUnit});
  EXPECT_NEAR(chor.frame(0)[1], 0.87, 0.001) << "the root where its channels put it, not 0.87 + 0.9979";
  std::cout << fmt::format("Blender's BVH import vs chor, a root OFFSET with position channels: largest joint "
                           "difference {:.4f} mm over {} joints x {} frames\n",
                           worst * 1000, chor.joints(), chor.frames());
}

TEST_F(Blender, BvhToFbxReportsBlendersFailureAndLeavesNoFile) {
  const fs::path broken = tmp->file("broken.bvh", "HIERARCHY\nROOT hip\n{\n  OFFSET 0 0\n");
  const fs::path fbx = tmp->path / "broken.fbx";
  const auto r = test::run_shell(fmt::format("CHOR_BLENDER={} {}/scripts/bvh-to-fbx.sh {} {}", blender, CHOR_SOURCE_DIR,
                                             broken.string(), fbx.string()));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("Blender failed to convert " + broken.string()), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(fbx));
  for (const auto& e : fs::directory_iterator(tmp->path))
    EXPECT_EQ(e.path().filename().string().find(".bvh-to-fbx."), std::string::npos) << "left behind: " << e.path();
}

// Bad arguments are refused before Blender is looked for (so this runs, and
// passes, on a machine without it: scripts/setup.sh does not install it).
TEST(BlenderBvhToFbx, RefusesAMissingInputAndAnUnwritableOutputNamingThem) {
  test::TempDir tmp;
  const fs::path bvh = tmp.file("dance.bvh", "HIERARCHY\nROOT hip\n");
  const fs::path not_bvh = tmp.file("notes.txt", "hello\n");
  struct Case {
    std::string args, message;
    int exit_code;
  };
  const std::string out = (tmp.path / "dance.fbx").string();
  const std::vector<Case> cases = {
      {(tmp.path / "missing.bvh").string() + " " + out, "missing.bvh: no such file", 2},
      {not_bvh.string() + " " + out, "not a BVH file", 2},
      {bvh.string() + " " + (tmp.path / "no-such-folder/dance.fbx").string(),
       "folder " + (tmp.path / "no-such-folder").string() + " does not exist", 2},
      {bvh.string() + " " + (not_bvh / "dance.fbx").string(), "is not a folder", 2},
      {bvh.string() + " /proc/dance.fbx", "cannot write in folder /proc", 2},  // unwritable even for root
      {bvh.string() + " " + tmp.path.string(), "is a folder", 2},
      {bvh.string() + " " + out + " yards", "unknown length unit 'yards'", 2},
      {bvh.string(), "usage:", 2},
  };
  const std::string script = std::string(CHOR_SOURCE_DIR) + "/scripts/bvh-to-fbx.sh ";
  for (const Case& c : cases) {
    const auto r = test::run_shell(script + c.args);
    EXPECT_EQ(r.exit_code, c.exit_code) << c.args << "\n" << r.output;
    EXPECT_NE(r.output.find(c.message), std::string::npos) << c.args << "\n" << r.output;
  }
  EXPECT_FALSE(fs::exists(out));
  const auto r = test::run_shell("CHOR_BLENDER=/no/such/blender " + script + bvh.string() + " " + out);
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_NE(r.output.find("apt-get install blender"), std::string::npos) << r.output;
  for (const auto& e : fs::directory_iterator(tmp.path))  // the temporary FBX made before Blender is looked for
    EXPECT_EQ(e.path().filename().string().find(".bvh-to-fbx."), std::string::npos) << "left behind: " << e.path();
}

}  // namespace
}  // namespace chor
