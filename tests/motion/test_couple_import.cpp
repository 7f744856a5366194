// Importing couples (motion/couple_import.hpp): finding the pairs by number
// or by a map file, aligning two recordings of one take, and the errors that
// name both files.
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "common/errors.hpp"
#include "motion/clip_store.hpp"
#include "motion/couple_clip.hpp"
#include "motion/couple_import.hpp"
#include "motion/import.hpp"
#include "test_util.hpp"

namespace chor {
namespace {

namespace fs = std::filesystem;

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

ImportOptions salsa_options() {
  ImportOptions o;
  o.fps_in = {parse_fps_override("60")};
  return o;
}

// `frames` frames of a Kinect25 body walking along X at `fps`, offset by `x0`.
Clip walking(std::size_t frames, double fps, float x0, const std::string& name) {
  Clip c;
  c.name = name;
  c.skeleton = kinect25_skeleton();
  c.fps = fps;
  c.positions.resize(frames * 25 * 3);
  for (std::size_t t = 0; t < frames; ++t)
    for (std::size_t j = 0; j < 25; ++j) {
      float* p = c.frame(t) + j * 3;
      p[0] = x0 + 0.01f * static_cast<float>(t) + 0.001f * static_cast<float>(j);
      p[1] = 0.04f * static_cast<float>(j);
      p[2] = 0.5f;
    }
  c.source.path = name;
  return c;
}

// ---------------------------------------------------------------- pairing by number

TEST(CoupleImport, PairsTheRealSalsaTakesByNumber) {
  const fs::path salsa = test::shared_data("cmu-dance/salsa");
  const std::vector<fs::path> files = collect_motion_files({salsa});
  ASSERT_EQ(files.size(), 26u);
  const std::vector<CouplePaths> pairs = pair_by_number(files);
  ASSERT_EQ(pairs.size(), 13u);
  EXPECT_EQ(pairs.front(), (CouplePaths{salsa / "01.bvh", salsa / "16.bvh"}));
  EXPECT_EQ(pairs.back(), (CouplePaths{salsa / "15.bvh", salsa / "30.bvh"}));
  for (const CouplePaths& p : pairs)
    EXPECT_EQ(std::stoi(p.b.stem().string()), std::stoi(p.a.stem().string()) + 15) << p.a << " + " << p.b;
}

TEST(CoupleImport, FilesWithoutAPartnerAreAnErrorThatListsThem) {
  // 02 has no 17; x is no number; 03's 18 is in another folder.
  const std::vector<fs::path> files = {"/d/01.bvh", "/d/16.bvh", "/d/02.bvh", "/d/x.bvh", "/d/03.bvh", "/e/18.bvh"};
  const std::string what = test::expect_input_error([&] { pair_by_number(files); }, "/d/02.bvh", "couples");
  for (const char* f : {"/d/02.bvh", "/d/03.bvh", "/d/x.bvh", "/e/18.bvh"}) EXPECT_TRUE(contains(what, f)) << what;
  EXPECT_FALSE(contains(what, "/d/01.bvh")) << what;
  EXPECT_TRUE(contains(what, "4 file(s) have no partner")) << what;
  EXPECT_TRUE(contains(what, "--pair-map")) << what;
  // Another offset pairs other files; a file is some file's B or an A, not both.
  EXPECT_EQ(pair_by_number({"/d/1.bvh", "/d/2.bvh", "/d/3.bvh", "/d/4.bvh"}, 1),
            (std::vector<CouplePaths>{{"/d/1.bvh", "/d/2.bvh"}, {"/d/3.bvh", "/d/4.bvh"}}));
  test::expect_input_error([] { pair_by_number({"/d/1.bvh", "/d/2.bvh", "/d/3.bvh"}, 1); }, "/d/3.bvh", "couples");
  EXPECT_THROW(pair_by_number({"/d/1.bvh"}, 0), ParameterError);
}

// ---------------------------------------------------------------- pair maps

TEST(CoupleImport, APairMapNamesPairsRelativeToItsFolder) {
  test::TempDir tmp;
  fs::create_directories(tmp.path / "takes");
  for (const char* f : {"takes/lead.bvh", "takes/follow.bvh"}) tmp.file(f, "x");
  const fs::path salsa = test::shared_data("cmu-dance/salsa");
  const fs::path map = tmp.file("pairs.json", R"({"pairs": [["takes/lead.bvh", "takes/follow.bvh"], [")" +
                                                  (salsa / "02.bvh").string() + R"(", ")" +
                                                  (salsa / "17.bvh").string() + R"("]]})");
  const std::vector<CouplePaths> pairs = read_pair_map(map);
  ASSERT_EQ(pairs.size(), 2u);
  EXPECT_EQ(pairs[0], (CouplePaths{tmp.path / "takes/lead.bvh", tmp.path / "takes/follow.bvh"}));
  EXPECT_EQ(pairs[1], (CouplePaths{(salsa / "02.bvh").lexically_normal(), (salsa / "17.bvh").lexically_normal()}));
}

struct BadMap {
  const char* label;
  std::string json;
  std::string field, expected;
};

void PrintTo(const BadMap& m, std::ostream* os) { *os << m.label; }

class CoupleImportBadMap : public ::testing::TestWithParam<BadMap> {};

TEST_P(CoupleImportBadMap, NamesTheMapAndTheField) {
  test::TempDir tmp;
  for (const char* f : {"a.bvh", "b.bvh", "c.bvh"}) tmp.file(f, "x");
  const fs::path map = tmp.file("pairs.json", GetParam().json);
  const std::string what = test::expect_input_error([&] { read_pair_map(map); }, map.string(), GetParam().field);
  EXPECT_TRUE(contains(what, GetParam().expected)) << what;
}

INSTANTIATE_TEST_SUITE_P(
    Cases, CoupleImportBadMap,
    ::testing::Values(BadMap{"missing_file", R"({"pairs": [["a.bvh", "b.bvh"], ["c.bvh", "d.bvh"]]})", "pairs[1][1]",
                             "no such file"},
                      BadMap{"file_in_two_pairs", R"({"pairs": [["a.bvh", "b.bvh"], ["c.bvh", "./a.bvh"]]})",
                             "pairs[1][1]", "is pairs[0][0] already"},
                      BadMap{"same_file_twice", R"({"pairs": [["a.bvh", "a.bvh"]]})", "pairs[0][1]",
                             "is pairs[0][0] already"},
                      BadMap{"three_files", R"({"pairs": [["a.bvh", "b.bvh", "c.bvh"]]})", "pairs[0]",
                             "must be [A, B]"},
                      BadMap{"not_a_name", R"({"pairs": [["a.bvh", 7]]})", "pairs[0][1]", "must be a file name"},
                      BadMap{"no_pairs", R"({"pairs": []})", "pairs", "non-empty"},
                      BadMap{"no_pairs_field", R"({"couples": []})", "pairs", "missing"}),
    [](const auto& info) { return std::string(info.param.label); });

// ---------------------------------------------------------------- alignment

TEST(CoupleImport, PartnersAtDifferentRatesAreAnErrorNamingBoth) {
  const std::string what = test::expect_input_error(
      [] { couple_of(walking(100, 60, 0, "a.bvh"), walking(200, 120, 1, "b.bvh"), "a.bvh", "b.bvh", "ab"); }, "a.bvh",
      "couple");
  EXPECT_TRUE(contains(what, "a.bvh (60 fps) and b.bvh (120 fps) differ in rate")) << what;
}

TEST(CoupleImport, FrameCountsBeyondTheToleranceCannotBeAligned) {
  EXPECT_EQ(couple_frame_tolerance(100, 99), 2u);
  EXPECT_EQ(couple_frame_tolerance(1122, 1130), 11u);
  const std::string what = test::expect_input_error(
      [] { couple_of(walking(100, 30, 0, "a.bvh"), walking(97, 30, 1, "b.bvh"), "a.bvh", "b.bvh", "ab"); }, "a.bvh",
      "couple");
  EXPECT_TRUE(contains(what, "a.bvh (100 frames) and b.bvh (97 frames, at 30 fps) cannot be aligned")) << what;
}

TEST(CoupleImport, ASmallDifferenceIsCutToTheOverlap) {
  const Clip a = walking(302, 30, 0, "a.bvh"), b = walking(300, 30, 2, "b.bvh");
  const Clip couple = couple_of(a, b, "a.bvh", "b.bvh", "ab");
  ASSERT_EQ(couple.frames(), 300u);
  EXPECT_EQ(couple.joints(), 50u);
  EXPECT_TRUE(is_couple(couple.skeleton));
  EXPECT_EQ(dancer_of(couple, 0).positions, slice_frames(a, 0, 300).positions);
  EXPECT_EQ(dancer_of(couple, 1).positions, b.positions);
  EXPECT_EQ(couple.source.partner_path, "b.bvh");
  EXPECT_EQ(dancer_of(couple, 1).source.path, "b.bvh");
  EXPECT_EQ(swap_dancers(couple).source.path, "b.bvh");
}

TEST(CoupleImport, PartnersOnDifferentSkeletonsAreRefused) {
  Clip b = walking(50, 30, 1, "b.bvh");
  b.skeleton.names[3] = "Skull";
  const std::string what = test::expect_input_error(
      [&] { couple_of(walking(50, 30, 0, "a.bvh"), b, "a.bvh", "b.bvh", "ab"); }, "a.bvh", "couple");
  EXPECT_TRUE(contains(what, "a.bvh (25 joints) and b.bvh (25 joints) are on different skeletons")) << what;
}

// The real take 01: each partner as chor import imports it alone, and
// together, at the files' heights (alone, each would stand on its own floor;
// together they stand on one: Floor.ACoupleIsMovedByOneAmount).
TEST(CoupleImport, ARealTakeHoldsBothPartnersAsImportedAlone) {
  const fs::path salsa = test::shared_data("cmu-dance/salsa");
  CoupleReport report;
  ImportOptions kept = salsa_options();
  kept.keep_height = true;
  const Clip couple = import_couple({salsa / "01.bvh", salsa / "16.bvh"}, kept, "salsa/01+16", &report);
  const Clip a = import_clip(salsa / "01.bvh", kept), b = import_clip(salsa / "16.bvh", kept);
  EXPECT_EQ(report.frames[0], a.frames());
  EXPECT_EQ(report.frames[1], b.frames());
  ASSERT_EQ(a.frames(), b.frames()) << "the salsa partners have equal frame counts";
  EXPECT_EQ(couple.frames(), a.frames());
  EXPECT_DOUBLE_EQ(couple.fps, 30);
  EXPECT_EQ(dancer_of(couple, 0).positions, a.positions);
  EXPECT_EQ(dancer_of(couple, 1).positions, b.positions);
  EXPECT_EQ(couple.source.path, (salsa / "01.bvh").string());
  EXPECT_EQ(couple.source.partner_path, (salsa / "16.bvh").string());
  EXPECT_FALSE(report.maps[0].map.targets.empty()) << "the CMU body was mapped onto Kinect25";
  // Kept at each file's rate (--fps 0), a leader read at 120 and a follower at 60 are not one rate.
  ImportOptions own = salsa_options();
  own.fps = 0;
  own.fps_in.push_back(parse_fps_override("01.bvh=120"));
  const std::string what = test::expect_input_error(
      [&] { import_couple({salsa / "01.bvh", salsa / "16.bvh"}, own, "x"); }, (salsa / "01.bvh").string(), "couple");
  EXPECT_TRUE(contains(what, "(120 fps) and " + (salsa / "16.bvh").string() + " (60 fps)")) << what;
  // Resampled to one rate, a leader read at twice its rate lasts half as long: not one take.
  ImportOptions wrong = salsa_options();
  wrong.fps_in.push_back(parse_fps_override("01.bvh=120"));
  const std::string counts = test::expect_input_error(
      [&] { import_couple({salsa / "01.bvh", salsa / "16.bvh"}, wrong, "x"); }, (salsa / "01.bvh").string(),
      "couple");
  EXPECT_TRUE(contains(counts, "cannot be aligned")) << counts;
}

TEST(CoupleImport, ACoupleClipFileIsNotImportedAsOneDancer) {
  test::TempDir tmp;
  save_clip(couple_of(walking(40, 30, 0, "a"), walking(40, 30, 1, "b"), "a", "b", "ab"), tmp.path);
  const std::string what =
      test::expect_input_error([&] { import_clip(tmp.path / "ab.json", {}); }, (tmp.path / "ab.json").string(),
                               "skeleton");
  EXPECT_TRUE(contains(what, "--couples")) << what;
}

const std::string kTinyBvh =
    "HIERARCHY\nROOT a\n{\n OFFSET 0 0 0\n CHANNELS 3 Xposition Yposition Zposition\n"
    " End Site\n {\n  OFFSET 0 1 0\n }\n}\n"
    "MOTION\nFrames: 2\nFrame Time: 0.1\n0 0 0\n1 1 1\n";

TEST(CoupleImport, ALeaderWhoseSkeletonCannotBeMappedGetsImportsOwnError) {
  test::TempDir tmp;
  const fs::path tiny = tmp.file("01.bvh", kTinyBvh);
  const fs::path follower = test::shared_data("cmu-dance/salsa/16.bvh");
  std::string alone;
  try {
    import_clip(tiny, salsa_options());
    FAIL() << "a two-joint body was put on Kinect25";
  } catch (const InputError& e) {
    alone = e.what();
  }
  ASSERT_FALSE(alone.empty());
  try {
    import_couple({tiny, follower}, salsa_options(), "x");
    FAIL() << "a two-joint leader was put on Kinect25";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), alone);
    EXPECT_EQ(e.file(), tiny.string());
  }
}

}  // namespace
}  // namespace chor
