// chor import --couples as a user runs it: the CMU salsa takes as a couple
// corpus, pair maps, and the errors that name both partners.
#include <cmath>
#include <filesystem>
#include <set>

#include <gtest/gtest.h>

#include "eval/couple.hpp"
#include "motion/corpus.hpp"
#include "motion/couple_clip.hpp"
#include "motion/import.hpp"
#include "test_util.hpp"

namespace chor {
namespace {

namespace fs = std::filesystem;
using test::run_chor;

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

std::string salsa() { return test::shared_data("cmu-dance/salsa").string(); }

// The figures of two clips, to compare: every field.
void expect_same_stats(const eval::CoupleStats& x, const eval::CoupleStats& y) {
  EXPECT_EQ(x.frames, y.frames);
  EXPECT_DOUBLE_EQ(x.root_distance_median, y.root_distance_median);
  EXPECT_DOUBLE_EQ(x.root_distance_p5, y.root_distance_p5);
  EXPECT_DOUBLE_EQ(x.root_distance_p95, y.root_distance_p95);
  EXPECT_DOUBLE_EQ(x.velocity_coupling, y.velocity_coupling);
  EXPECT_DOUBLE_EQ(x.interpenetration, y.interpenetration);
  EXPECT_DOUBLE_EQ(x.closest_joint_median, y.closest_joint_median);
  EXPECT_DOUBLE_EQ(x.closest_joint_p5, y.closest_joint_p5);
}

TEST(CliCouples, ImportsTheSalsaTakesAsACoupleCorpus) {
  test::TempDir tmp;
  const fs::path out = tmp.path / "couples";
  const auto r = run_chor("import --couples " + salsa() + " --fps-in 60 -o " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(contains(r.output, "kinect25-couple, 50 joints (150 values a frame)")) << r.output;
  EXPECT_TRUE(contains(r.output, "dancers      2")) << r.output;
  EXPECT_TRUE(contains(r.output, "salsa/01+16")) << r.output;
  EXPECT_TRUE(contains(r.output, "01.bvh + 16.bvh")) << r.output;
  const Corpus c = load_corpus(out);
  EXPECT_EQ(c.skeleton_name, "kinect25-couple");
  EXPECT_TRUE(is_couple(c.skeleton));
  ASSERT_EQ(c.clips.size(), 13u);
  EXPECT_EQ(c.split_mode, "clips");
  EXPECT_EQ(c.normalization.mean.size(), 150u);
  // Validation is whole takes: every clip is a whole recording, no take is in both splits.
  std::set<std::string> train, validation;
  for (const CorpusClip& cc : c.clips) {
    EXPECT_EQ(cc.clip.joints(), 50u);
    EXPECT_EQ(cc.source_begin, 0u) << cc.clip.name;
    EXPECT_EQ(cc.source_end, cc.clip.frames()) << cc.clip.name;
    EXPECT_EQ(cc.clip.name.find('#'), std::string::npos) << cc.clip.name;
    const int a = std::stoi(cc.clip.name.substr(6, 2)), b = std::stoi(cc.clip.name.substr(9, 2));
    EXPECT_EQ(b, a + 15) << cc.clip.name;
    (cc.split == Split::Validation ? validation : train).insert(cc.clip.name);
  }
  EXPECT_GE(validation.size(), 1u);
  for (const std::string& v : validation) EXPECT_EQ(train.count(v), 0u) << v;
  // The first take's figures are those of its two files imported alone, at
  // their own heights (--keep-height: alone, each would stand on its own floor).
  ASSERT_EQ(c.clips[0].clip.name, "salsa/01+16");
  const fs::path kept_out = tmp.path / "kept";
  const auto kept = run_chor("import --couples " + salsa() + " --fps-in 60 --keep-height -o " + kept_out.string());
  ASSERT_EQ(kept.exit_code, 0) << kept.output;
  const Clip kept_couple = load_corpus(kept_out).clips[0].clip;
  ImportOptions o;
  o.fps_in = {parse_fps_override("60")};
  o.keep_height = true;
  const Clip a = import_clip(salsa() + "/01.bvh", o), b = import_clip(salsa() + "/16.bvh", o);
  expect_same_stats(eval::couple_stats(dancer_of(kept_couple, 0), dancer_of(kept_couple, 1), "corpus"),
                    eval::couple_stats(a, b, "files"));
  // Stood on the floor, both dancers move by one amount (issue 29): every joint's height by the same.
  const Clip& stood = c.clips[0].clip;
  ASSERT_EQ(stood.positions.size(), kept_couple.positions.size());
  const double shift = stood.positions[1] - kept_couple.positions[1];
  EXPECT_GT(std::abs(shift), 0.02) << "CMU's 01+16 stands 2.9 cm lower";
  for (std::size_t i = 0; i < stood.positions.size(); ++i)
    ASSERT_NEAR(stood.positions[i] - kept_couple.positions[i], i % 3 == 1 ? shift : 0.0, 2e-5) << "value " << i;
  EXPECT_EQ(c.clips[0].clip.source.partner_path, salsa() + "/16.bvh");
  // chor info says what it is.
  const auto info = run_chor("info " + out.string());
  ASSERT_EQ(info.exit_code, 0) << info.output;
  EXPECT_TRUE(contains(info.output, "dancers      2 (a couple corpus")) << info.output;
  EXPECT_TRUE(contains(info.output, "B:HandTipRight")) << info.output;
}

// A folder of copies of salsa files, as a user's own takes (copies, not
// links: a clip's name is its path below the input folder, links resolved).
fs::path takes(const test::TempDir& tmp, const std::vector<std::string>& files) {
  const fs::path dir = tmp.path / "takes";
  fs::create_directories(dir);
  for (const std::string& f : files) fs::copy_file(salsa() + "/" + f, dir / f);
  return dir;
}

TEST(CliCouples, APairMapNamesThePairs) {
  test::TempDir tmp;
  const fs::path dir = takes(tmp, {"02.bvh", "03.bvh", "17.bvh", "18.bvh"});
  tmp.file("takes/pairs.json", R"({"pairs": [["03.bvh", "18.bvh"], ["17.bvh", "02.bvh"]]})");
  const std::string map = (dir / "pairs.json").string();
  const auto r = run_chor("import --couples --pair-map " + map + " --fps-in 60 --val-fraction 0 -o " +
                          (tmp.path / "c").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const Corpus c = load_corpus(tmp.path / "c");
  ASSERT_EQ(c.clips.size(), 2u);
  EXPECT_EQ(c.clips[0].clip.name, "takes/03+18");
  EXPECT_EQ(c.clips[1].clip.name, "takes/17+02") << "the map says who is A";
  // With inputs, the map must pair exactly the files found (the map itself aside).
  const auto same = run_chor("import --couples " + dir.string() + " --pair-map " + map +
                             " --fps-in 60 --val-fraction 0 -q -o " + (tmp.path / "d").string());
  EXPECT_EQ(same.exit_code, 0) << same.output;
  fs::copy_file(salsa() + "/04.bvh", dir / "04.bvh");
  const auto extra = run_chor("import --couples " + dir.string() + " --pair-map " + map + " -o " +
                              (tmp.path / "e").string());
  EXPECT_EQ(extra.exit_code, 1) << extra.output;
  EXPECT_TRUE(contains(extra.output, (dir / "04.bvh").string() + ": couples: is in none of")) << extra.output;
  const auto unmapped = run_chor("import --couples --pair-map " + map + " " + salsa() + "/01.bvh -o " +
                                 (tmp.path / "f").string());
  EXPECT_EQ(unmapped.exit_code, 1) << unmapped.output;
  EXPECT_TRUE(contains(unmapped.output, map + ": pairs[0][0]: ")) << unmapped.output;
  EXPECT_FALSE(fs::exists(tmp.path / "e"));
}

TEST(CliCouples, BadCouplesAreOneClearError) {
  test::TempDir tmp;
  const fs::path dir = takes(tmp, {"01.bvh", "16.bvh", "02.bvh"});
  const std::string out = " -o " + (tmp.path / "c").string();
  auto r = run_chor("import --couples " + dir.string() + " --fps-in 60" + out);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_TRUE(contains(r.output, (dir / "02.bvh").string() + ": couples: 1 file(s) have no partner")) << r.output;
  EXPECT_TRUE(contains(r.output, "--pair-map")) << r.output;
  r = run_chor("import --couples " + dir.string() + " --split chunks" + out);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_TRUE(contains(r.output, "whole takes")) << r.output;
  r = run_chor("import " + dir.string() + " --couple-offset 1" + out);
  EXPECT_NE(r.exit_code, 0) << r.output;
  EXPECT_TRUE(contains(r.output, "--couples")) << r.output;
  // Partners read at rates that make their durations differ cannot be aligned: both files named.
  fs::remove(dir / "02.bvh");
  r = run_chor("import --couples " + dir.string() + " --fps-in 60 --fps-in 16.bvh=120" + out);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_TRUE(contains(r.output, (dir / "01.bvh").string() + ": couple: " + (dir / "01.bvh").string())) << r.output;
  EXPECT_TRUE(contains(r.output, (dir / "16.bvh").string() + " (")) << r.output;
  EXPECT_TRUE(contains(r.output, "cannot be aligned")) << r.output;
  EXPECT_FALSE(fs::exists(tmp.path / "c"));
}

TEST(CliCouples, ALeaderThatCannotBeMappedGetsImportsOwnError) {
  test::TempDir tmp;
  const fs::path dir = tmp.path / "takes";
  fs::create_directories(dir);
  const std::string tiny =
      "HIERARCHY\nROOT a\n{\n OFFSET 0 0 0\n CHANNELS 3 Xposition Yposition Zposition\n End Site\n {\n  OFFSET 0 1 "
      "0\n }\n}\nMOTION\nFrames: 2\nFrame Time: 0.1\n0 0 0\n1 1 1\n";
  tmp.file("takes/01.bvh", tiny);
  fs::copy_file(salsa() + "/16.bvh", dir / "16.bvh");
  const auto alone = run_chor("import " + (dir / "01.bvh").string() + " -o " + (tmp.path / "a").string());
  ASSERT_EQ(alone.exit_code, 1) << alone.output;
  const auto couple = run_chor("import --couples " + dir.string() + " -q -o " + (tmp.path / "b").string());
  EXPECT_EQ(couple.exit_code, 1) << couple.output;
  EXPECT_EQ(couple.output, alone.output);
}

}  // namespace
}  // namespace chor
