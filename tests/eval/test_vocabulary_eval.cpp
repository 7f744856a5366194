// chor eval --vocabulary (issue 32): a movement vocabulary on a corpus of three
// styles' held-out takes: poses compared facing one way, the report's counts
// and shares, its JSON and targets, and the verb as a user runs it.
#include <filesystem>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/errors.hpp"
#include "eval/vocabulary_eval.hpp"
#include "model/partner_encoding.hpp"
#include "motion/augment.hpp"
#include "motion/clip_store.hpp"
#include "motion/corpus.hpp"
#include "motion/import.hpp"
#include "shared_fixture.hpp"
#include "test_util.hpp"
#include "tiny_run.hpp"
#include "vocabulary_run.hpp"

namespace chor::eval {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// Ten seconds of a take of each style, the last fifth of each held out; saved once a build.
const fs::path& three_styles() {
  static const fs::path corpus = test::shared_fixture("three-styles", [](const fs::path& dir) {
    std::vector<Clip> clips;
    for (const std::string file : {"salsa/02.bvh", "indian/08.bvh", "martial/03.bvh"}) {
      const ImportOptions o = file.starts_with("salsa") ? test::salsa_options() : ImportOptions{};
      Clip c = slice_frames(import_clip(test::shared_data("cmu-dance/" + file), o), 0, 300);
      c.name = file.substr(0, file.find('.'));
      clips.push_back(std::move(c));
    }
    save_corpus(build_corpus(std::move(clips), {.val_fraction = 0.2, .mode = "chunks", .seed = 1}, "kinect25"),
                dir / "corpus", false);
    return true;
  }) / "corpus";
  return corpus;
}

TEST(VocabularyEval, PosesAreComparedRootRelativeAndFacingOneWay) {
  const Clip take = slice_frames(test::short_salsa_corpus().clips[0].clip, 0, 40);
  const auto hips = *model::hip_joints(take.skeleton);
  const int root = 0;
  Clip moved = rotate_about_vertical(take, 1.2);
  for (std::size_t i = 0; i < moved.positions.size(); ++i) moved.positions[i] += i % 3 == 1 ? 0.0f : 2.5f;
  const std::vector<float> a = facing_frames(take, root, hips), b = facing_frames(moved, root, hips);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) ASSERT_NEAR(a[i], b[i], 1e-4) << i;
  for (std::size_t t = 0; t < take.frames(); ++t) {
    const float* f = a.data() + t * take.joints() * 3;
    EXPECT_FLOAT_EQ(f[root * 3], 0);
    EXPECT_NEAR(f[hips.first * 3 + 2] - f[hips.second * 3 + 2], 0, 1e-5) << "the hip line along x";
    EXPECT_GT(f[hips.first * 3] - f[hips.second * 3], 0);
  }
  // A mirrored pose does not face the same way: the measure tells mirror images apart.
  const std::vector<float> m = facing_frames(mirror_clip(take, mirror_map(take.skeleton)), root, hips);
  double apart = 0;
  for (std::size_t i = 0; i < a.size(); ++i) apart = std::max(apart, static_cast<double>(std::abs(a[i] - m[i])));
  EXPECT_GT(apart, 0.05);
}

TEST(VocabularyEval, TheReportCountsTheHeldOutPhrasesAndSaysWhatTheSymbolsSeparate) {
  VocabularyEvalSettings s;
  s.generation.seed = 3;
  const VocabularyReport r = evaluate_vocabulary(test::vocabulary_run(), three_styles(), s);
  ASSERT_EQ(r.takes.size(), 3u) << "each clip's held-out tail";
  EXPECT_EQ(r.latent, 4);
  // 60 held-out frames a take: 5 phrases from frame 1 composed, 6 notated from frame 0, 5 from frame 3.
  EXPECT_EQ(r.reconstruction.phrases, 15u);
  EXPECT_EQ(r.stability.shift_phrases, 15u);
  for (double m : {r.reconstruction.composed_m, r.reconstruction.nearest_training_m, r.reconstruction.mean_pose_m}) {
    EXPECT_GT(m, 0);
    EXPECT_LT(m, 1.0);
  }
  EXPECT_GE(r.stability.shift_kept, 0);
  EXPECT_LE(r.stability.shift_kept, 1);
  EXPECT_LE(r.stability.mirror_pairs, r.symbols);
  EXPECT_EQ(r.styles.styles, (std::vector<std::string>{"indian", "martial", "salsa"}));
  EXPECT_GE(r.styles.purity, 1.0 / 3 - 1e-9) << "no symbol is purer than its most frequent style";
  EXPECT_LE(r.styles.purity, 1.0);
  EXPECT_GE(r.styles.nmi, 0);
  EXPECT_LE(r.styles.nmi, 1.0 + 1e-9);
  EXPECT_NEAR(r.styles.majority_baseline, 1.0 / 3, 1e-9) << "one take of each style held out, alike in length";
  // 240 training frames a take: 24 phrases each, 72 in all; a phrase, and its neighbours in time (two, or one
  // at a take's ends), are left out of what it retrieves.
  EXPECT_NEAR(r.retrieval.same_take_chance, (22 * 21.0 / 69 + 2 * 22.0 / 70) / 24, 1e-9);
  EXPECT_NEAR(r.retrieval.same_style_chance, 1.0 / 3, 1e-9);
  ASSERT_EQ(r.matches.size(), 3u);
  for (const TakeMatch& m : r.matches) {
    EXPECT_LT(m.pose_own, 10) << m.take;
    EXPECT_FALSE(m.recorded_nearer) << m.take << ": one recording a style, its held-out tail not another take";
  }
  EXPECT_GE(r.distinct_held_out, 1u);
  EXPECT_LE(r.distinct_held_out, r.symbols);
  const json j = to_json(r);
  EXPECT_EQ(j.at("format"), "chor.eval.vocabulary");
  EXPECT_EQ(j.at("targets").size(), 4u);
  EXPECT_TRUE(j.at("matches").at(0).at("recorded_nearer").is_null());
  EXPECT_EQ(j.at("nll_per_frame").at("own"), r.nll_own);
  EXPECT_LT(r.nll_own, r.nll_zero);
  const std::vector<VocabularyTarget> t = vocabulary_targets(r);
  EXPECT_EQ(t[1].met, r.stability.shift_kept >= 0.6);
  EXPECT_EQ(t[2].value, static_cast<double>(r.distinct_held_out));
}

TEST(VocabularyEval, TheCliReportsAndRefusesOtherKindsOfModel) {
  test::TempDir tmp;
  const std::string args = "eval --vocabulary --model " + test::vocabulary_run().string() + " --corpus " +
                           three_styles().string();
  const auto r = test::run_chor(args + " -o " + (tmp.path / "v.json").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* line : {"reconstruction, 15 phrases", "under a 0.1 s shift", "styles (indian, martial, salsa)",
                           "symbols kept under a time shift"})
    EXPECT_NE(r.output.find(line), std::string::npos) << line << "\n" << r.output;
  EXPECT_EQ(read_json_file(tmp.path / "v.json").at("held_out").size(), 3u);
  const auto solo = test::run_chor(std::string("eval --vocabulary --model ") + CHOR_SOURCE_DIR +
                                   "/models/cmu-dance --corpus " + three_styles().string());
  EXPECT_EQ(solo.exit_code, 2) << solo.output;
  EXPECT_NE(solo.output.find("eval --vocabulary takes a movement vocabulary"), std::string::npos) << solo.output;
  EXPECT_EQ(test::run_chor(args + " --duet").exit_code, 2);
}

}  // namespace
}  // namespace chor::eval
