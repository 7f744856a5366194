// chor eval --duet (eval/duet.hpp): a partner model on held-out salsa takes
// beside real couples and both baselines, and what it refuses.
#include <filesystem>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "common/errors.hpp"
#include "eval/duet.hpp"
#include "motion/corpus.hpp"
#include "motion/couple_clip.hpp"
#include "motion/import.hpp"
#include "train/trainer.hpp"
#include "salsa_couples.hpp"
#include "tiny_run.hpp"

namespace chor::eval {
namespace {

namespace fs = std::filesystem;

// Four takes, two held out; a partner run and its baseline 1, briefly trained.
struct Fixture {
  test::TempDir dir;
  fs::path corpus = dir.path / "couples", model = dir.path / "partner", zeroed = dir.path / "zeroed";
  Corpus couples;
  Fixture() {
    couples = test::salsa_couples({{"01", "16"}, {"02", "17"}, {"03", "18"}, {"04", "19"}}, 600, 0.5);
    save_corpus(couples, corpus, false);
    train::TrainConfig c = test::tiny_partner_config({.input = 75, .hidden = 32, .layers = 2, .mixtures = 2}, 60);
    train::train(couples, corpus.string(), c, model, false, [](const train::StepReport&) {});
    c.leader_zeroed = true;
    train::train(couples, corpus.string(), c, zeroed, false, [](const train::StepReport&) {});
  }
};

const Fixture& fixture() {
  static const Fixture* f = new Fixture;
  return *f;
}

DuetSettings short_settings() {
  DuetSettings s;
  s.variations = 2;
  s.max_seconds = 10;
  return s;
}

TEST(DuetEval, MethodsStandBesideRealCouplesMeasuredFromThePartnersStart) {
  const Fixture& f = fixture();
  const DuetReport r = evaluate_duet(f.model, f.zeroed, f.corpus, short_settings());
  ASSERT_EQ(r.takes.size(), 2u);
  ASSERT_EQ(r.methods.size(), 4u);
  EXPECT_EQ(r.methods[0].name, "real");
  EXPECT_EQ(r.methods[1].name, "model");
  EXPECT_EQ(r.methods[2].name, "leader zeroed (baseline 1)");
  EXPECT_EQ(r.methods[3].name, "shuffled partners (baseline 2)");
  EXPECT_EQ(r.methods[0].couples, 2u);
  EXPECT_EQ(r.methods[1].couples, 4u);
  EXPECT_EQ(r.methods[2].couples, 4u);
  EXPECT_EQ(r.methods[3].couples, 2u);
  // Real couples' figures are couple.hpp's on each held-out take from the start on (1 s), frame-weighted.
  double median = 0;
  std::size_t frames = 0;
  for (const CorpusClip& cc : f.couples.clips) {
    if (cc.split != Split::Validation) continue;
    const Clip take = slice_frames(cc.clip, 30, 300);
    const CoupleStats s = couple_stats(dancer_of(take, 0), dancer_of(take, 1), cc.clip.name);
    median += s.root_distance_median * static_cast<double>(s.frames);
    frames += s.frames;
  }
  EXPECT_EQ(r.methods[0].couple.frames, frames);
  EXPECT_NEAR(r.methods[0].couple.root_distance_median, median / static_cast<double>(frames), 1e-9);
  // Shuffled partners are real dance, but not with this leader.
  EXPECT_NE(r.methods[3].couple.velocity_coupling, r.methods[0].couple.velocity_coupling);
  EXPECT_NEAR(r.methods[3].follower.speed_mps, r.methods[0].follower.speed_mps, 0.5);
  for (const DuetMethod& m : r.methods) {
    fmt::print("  {:<32} root distance {:.2f} m, coupling {:+.2f}, interpenetration {:.1f} %, jerk {:.0f}\n",
               m.name, m.couple.root_distance_median, m.couple.velocity_coupling, 100 * m.couple.interpenetration,
               m.follower.jerk_mps3);
    EXPECT_TRUE(std::isfinite(m.couple.root_distance_median)) << m.name;
    EXPECT_GT(m.follower.speed_mps, 0) << m.name;
  }
  const nlohmann::json j = to_json(r);
  EXPECT_EQ(j.at("format"), "chor.duet-eval");
  EXPECT_EQ(j.at("methods").at("model").at("couples"), 4);
  EXPECT_TRUE(j.at("methods").at("real").at("follower").contains("jerk_mps3"));
}

TEST(DuetEval, ASoloCorpusOrASoloModelIsRefused) {
  const Fixture& f = fixture();
  const std::string solo_corpus = (f.dir.path / "solo").string();
  Corpus solo = f.couples;
  solo = build_corpus({dancer_of(f.couples.clips[0].clip, 0), dancer_of(f.couples.clips[1].clip, 0)},
                      {.val_fraction = 0.5, .mode = "clips", .seed = 1}, "kinect25");
  save_corpus(solo, solo_corpus, false);
  test::expect_input_error([&] { evaluate_duet(f.model, std::nullopt, solo_corpus, short_settings()); }, solo_corpus,
                           "skeleton");
  const fs::path shipped = fs::path(CHOR_SOURCE_DIR) / "models" / "cmu-dance";
  test::expect_input_error([&] { evaluate_duet(f.model, shipped, f.corpus, short_settings()); },
                           (shipped / "config.json").string(), "kind");
  DuetSettings bad = short_settings();
  bad.variations = 0;
  EXPECT_THROW(evaluate_duet(f.model, std::nullopt, f.corpus, bad), ParameterError);
}

}  // namespace
}  // namespace chor::eval
