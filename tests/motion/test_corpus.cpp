#include <filesystem>
#include <set>

#include <gtest/gtest.h>

#include "common/errors.hpp"
#include "motion/clip_store.hpp"
#include "motion/corpus.hpp"
#include "motion/import.hpp"
#include "test_util.hpp"

namespace chor {
namespace {

namespace fs = std::filesystem;

Clip synthetic_clip(const std::string& name, std::size_t frames, float value) {
  Clip c;
  c.name = name;
  c.skeleton.names = {"root", "tip"};
  c.skeleton.parents = {-1, 0};
  c.skeleton.rest_offsets = {Vec3{0, 1, 0}, Vec3{0, 0.5, 0}};
  c.fps = 30;
  for (std::size_t t = 0; t < frames; ++t)
    for (int k = 0; k < 6; ++k) c.positions.push_back(value + 0.001f * static_cast<float>(t) + static_cast<float>(k));
  c.source = {name + ".bvh", "bvh", 120};
  return c;
}

std::vector<Clip> ten_clips() {
  std::vector<Clip> clips;
  for (int i = 0; i < 10; ++i) clips.push_back(synthetic_clip("c" + std::to_string(i), 100 + 10 * i, 0));
  return clips;
}

TEST(Corpus, SplitsByWholeClipsNearTheFraction) {
  const Corpus c = build_corpus(ten_clips(), {.val_fraction = 0.2, .mode = "auto", .seed = 3}, "native");
  EXPECT_EQ(c.split_mode, "clips");
  const double total = static_cast<double>(c.frames(Split::Train) + c.frames(Split::Validation));
  EXPECT_EQ(total, 1450);
  EXPECT_NEAR(c.frames(Split::Validation) / total, 0.2, 0.1);
  EXPECT_GE(c.clip_count(Split::Validation), 1u);
  for (const CorpusClip& cc : c.clips) EXPECT_EQ(cc.source_end - cc.source_begin, cc.clip.frames());
  // Another seed chooses other clips; the same seed the same ones.
  const Corpus again = build_corpus(ten_clips(), {.val_fraction = 0.2, .mode = "auto", .seed = 3}, "native");
  auto val_names = [](const Corpus& x) {
    std::set<std::string> s;
    for (const CorpusClip& cc : x.clips)
      if (cc.split == Split::Validation) s.insert(cc.clip.name);
    return s;
  };
  EXPECT_EQ(val_names(c), val_names(again));
}

TEST(Corpus, ChunkSplitKeepsContiguousNonOverlappingParts) {
  std::vector<Clip> one;
  one.push_back(synthetic_clip("solo", 1000, 0));
  const Corpus c = build_corpus(std::move(one), {.val_fraction = 0.1, .mode = "auto", .seed = 1}, "native");
  EXPECT_EQ(c.split_mode, "chunks") << "a single clip cannot be split by whole clips";
  ASSERT_EQ(c.clips.size(), 2u);
  EXPECT_EQ(c.clips[0].split, Split::Train);
  EXPECT_EQ(c.clips[0].source_begin, 0u);
  EXPECT_EQ(c.clips[0].source_end, 900u);
  EXPECT_EQ(c.clips[1].split, Split::Validation);
  EXPECT_EQ(c.clips[1].source_begin, 900u);
  EXPECT_EQ(c.clips[1].source_end, 1000u);
  // The validation chunk holds exactly the original frames 900..999.
  EXPECT_FLOAT_EQ(c.clips[1].clip.frame(0)[0], 0.9f);
  std::vector<Clip> one_more;
  one_more.push_back(synthetic_clip("solo", 1000, 0));
  EXPECT_THROW(build_corpus(std::move(one_more), {.val_fraction = 0.1, .mode = "clips", .seed = 1}, "native"),
               ParameterError);
}

TEST(Corpus, NormalizationUsesOnlyTrainingFrames) {
  std::vector<Clip> clips;
  clips.push_back(synthetic_clip("train", 900, 0));
  clips.push_back(synthetic_clip("val", 100, 1000));  // far away: would move the mean if it counted
  const Corpus c = build_corpus(std::move(clips), {.val_fraction = 0.1, .mode = "clips", .seed = 1}, "native");
  ASSERT_EQ(c.clips[1].split, Split::Validation);
  ASSERT_EQ(c.normalization.mean.size(), 6u);
  // Training values along dim 0: 0.001 t for t < 900: mean 0.4495, std ~0.2598.
  EXPECT_NEAR(c.normalization.mean[0], 0.4495, 1e-4);
  EXPECT_NEAR(c.normalization.std[0], 0.2598, 1e-3);
  EXPECT_NEAR(c.normalization.mean[3], 3.4495, 1e-4);
}

TEST(Corpus, ConstantDimensionsGetTheStdFloor) {
  Clip still = synthetic_clip("still", 50, 0);
  for (std::size_t i = 0; i < still.positions.size(); ++i) still.positions[i] = 1.f;
  std::vector<Clip> clips;
  clips.push_back(std::move(still));
  const Corpus c = build_corpus(std::move(clips), {.val_fraction = 0, .mode = "auto", .seed = 1}, "native");
  EXPECT_EQ(c.normalization.std[0], kMinStd);
  EXPECT_EQ(c.frames(Split::Validation), 0u);
}

TEST(Corpus, SavesAndLoadsExactly) {
  test::TempDir tmp;
  Corpus c = build_corpus(ten_clips(), {.val_fraction = 0.2, .mode = "auto", .seed = 5}, "native");
  c.clips[0].clip.confidence.assign(c.clips[0].clip.frames() * 2, 1);
  save_corpus(c, tmp.path / "corpus", false);
  const Corpus back = load_corpus(tmp.path / "corpus");
  ASSERT_EQ(back.clips.size(), c.clips.size());
  for (std::size_t i = 0; i < c.clips.size(); ++i) {
    EXPECT_EQ(back.clips[i].clip.positions, c.clips[i].clip.positions);
    EXPECT_EQ(back.clips[i].clip.confidence, c.clips[i].clip.confidence);
    EXPECT_EQ(back.clips[i].split, c.clips[i].split);
    EXPECT_EQ(back.clips[i].clip.name, c.clips[i].clip.name);
    EXPECT_EQ(back.clips[i].clip.source.path, c.clips[i].clip.source.path);
  }
  EXPECT_EQ(back.normalization.mean, c.normalization.mean);
  EXPECT_EQ(back.normalization.std, c.normalization.std);
  EXPECT_TRUE(back.skeleton.same_joints(c.skeleton));
  EXPECT_EQ(back.split_mode, c.split_mode);
  // Writing again needs replace; with it, the new corpus takes the old one's place.
  EXPECT_THROW(save_corpus(c, tmp.path / "corpus", false), ParameterError);
  save_corpus(c, tmp.path / "corpus", true);
  EXPECT_EQ(load_corpus(tmp.path / "corpus").clips.size(), c.clips.size());
}

TEST(Corpus, AFailedSaveLeavesNothingBehind) {
  test::TempDir tmp;
  Corpus c = build_corpus(ten_clips(), {.val_fraction = 0.2, .mode = "auto", .seed = 5}, "native");
  c.clips[3].clip.name = std::string(300, 'x');  // a file name longer than the file system allows
  EXPECT_ANY_THROW(save_corpus(c, tmp.path / "corpus", false));
  EXPECT_FALSE(fs::exists(tmp.path / "corpus"));
  EXPECT_TRUE(fs::is_empty(tmp.path)) << "the temporary folder must be removed";
}

TEST(Corpus, LoadRejectsDamagedFiles) {
  test::TempDir tmp;
  const Corpus c = build_corpus(ten_clips(), {.val_fraction = 0.2, .mode = "auto", .seed = 5}, "native");
  save_corpus(c, tmp.path / "corpus", false);
  const fs::path npy = tmp.path / "corpus" / "clips" / "0000-c0.npy";
  ASSERT_TRUE(fs::exists(npy));
  fs::resize_file(npy, fs::file_size(npy) - 8);
  try {
    load_corpus(tmp.path / "corpus");
    FAIL() << "truncated clip accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), npy.string());
  }
  tmp.file("corpus/corpus.json", "{\"format\": \"chor.corpus\", \"version\": 1}");
  try {
    load_corpus(tmp.path / "corpus");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "fps");
  }
  EXPECT_THROW(load_corpus(tmp.path / "nothing-here"), InputError);
}

TEST(Corpus, RejectsMixedSkeletonsAndRates) {
  std::vector<Clip> clips = ten_clips();
  clips[4].skeleton.names[1] = "other";
  EXPECT_THROW(build_corpus(clips, {}, "native"), InputError);
  clips = ten_clips();
  clips[2].fps = 60;
  EXPECT_THROW(build_corpus(clips, {}, "native"), InputError);
  EXPECT_THROW(build_corpus({}, {}, "native"), ParameterError);
  EXPECT_THROW(build_corpus(ten_clips(), {.val_fraction = 1.5}, "native"), ParameterError);
}

TEST(ClipStore, SavesAndLoadsAClipWithItsSidecar) {
  test::TempDir tmp;
  Clip c = synthetic_clip("phrase", 40, 2);
  c.confidence.assign(80, 2);
  c.confidence[7] = 0;
  save_clip(c, tmp.path);
  EXPECT_TRUE(fs::exists(tmp.path / "phrase.npy"));
  EXPECT_TRUE(fs::exists(tmp.path / "phrase.json"));
  const Clip back = load_clip(tmp.path / "phrase.npy");
  EXPECT_EQ(back.positions, c.positions);
  EXPECT_EQ(back.confidence, c.confidence);
  EXPECT_EQ(back.skeleton.names, c.skeleton.names);
  EXPECT_EQ(back.skeleton.rest_offsets, c.skeleton.rest_offsets);
  EXPECT_DOUBLE_EQ(back.fps, 30);
}

TEST(Import, KinectAndBvhMeetOnKinect25At30Fps) {
  ImportOptions o;
  o.fps_in = {parse_fps_override("salsa=60")};
  const Clip bvh = import_clip(test::shared_data("cmu-dance/salsa/01.bvh"), o);
  EXPECT_EQ(bvh.joints(), 25u);
  EXPECT_DOUBLE_EQ(bvh.fps, 30);
  EXPECT_EQ(bvh.frames(), 1122u) << "2243 frames at 60 fps";
  const Clip kin = import_clip(test::shared_data("kinect-v2/Ges01_wavehand.csv"), o);
  EXPECT_EQ(kin.joints(), 25u);
  EXPECT_DOUBLE_EQ(kin.fps, 30);
  EXPECT_EQ(kin.confidence.size(), kin.frames() * 25);
  EXPECT_TRUE(kin.skeleton.same_joints(bvh.skeleton));
}

TEST(Import, FpsOverridesAndFileCollection) {
  EXPECT_EQ(parse_fps_override("60").path_contains, "");
  EXPECT_EQ(parse_fps_override("salsa=60").path_contains, "salsa");
  EXPECT_THROW(parse_fps_override("salsa=fast"), ParameterError);
  EXPECT_THROW(parse_fps_override("-5"), ParameterError);
  ImportOptions o;
  o.fps_in = {parse_fps_override("100"), parse_fps_override("salsa=60")};
  EXPECT_DOUBLE_EQ(fps_override_for("data/salsa/01.bvh", o), 60);
  EXPECT_DOUBLE_EQ(fps_override_for("data/indian/04.bvh", o), 100);
  const auto files = collect_motion_files({test::shared_data("cmu-dance")});
  EXPECT_EQ(files.size(), 40u);
  EXPECT_TRUE(std::is_sorted(files.begin(), files.end()));
  EXPECT_THROW(collect_motion_files({"/no/such/folder"}), InputError);
}

}  // namespace
}  // namespace chor
