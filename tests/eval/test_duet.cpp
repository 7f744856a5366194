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
    c.partner->leader_zeroed = true;
    train::train(couples, corpus.string(), c, zeroed, false, [](const train::StepReport&) {});
  }
};

const Fixture& fixture() {
  static const Fixture* f = new Fixture;
  return *f;
}

DuetSettings short_settings() {
  DuetSettings s;
  s.generation.variations = 2;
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
  EXPECT_EQ(j.at("targets").size(), 10u);
  // Issue 30: the hands' closest distance, the followers' grounding and classifier test (none for baseline 2,
  // whose followers are the real ones).
  for (const DuetMethod& m : r.methods) {
    EXPECT_LE(m.couple.closest_joint_median, m.couple.hands_median + 1e-12) << m.name << ": hands are joints";
    EXPECT_LE(m.couple.hands_p5, m.couple.hands_median) << m.name;
    EXPECT_TRUE(std::isfinite(m.follower.ground.root_height_m)) << m.name;
    EXPECT_EQ(m.follower.classifier.has_value(), !m.name.starts_with("shuffled")) << m.name;
  }
  EXPECT_TRUE(j.at("methods").at("model").at("hands_m").at("median").is_number());
  EXPECT_TRUE(j.at("methods").at("model").at("follower").at("classifier").at("groups").at("jerk").is_number());
  EXPECT_TRUE(j.at("methods").at("shuffled partners (baseline 2)").at("follower").at("classifier").is_null());
  EXPECT_TRUE(j.at("methods").at("real").at("follower").at("grounding").at("knee_angle_deg").is_number());
}

// Each target holds the model against the real couples' figure: real couples
// meet them all, and a partner that wanders off meets none of the distances.
TEST(DuetEval, TheTargetsHoldThePartnerToRealCouples) {
  DuetReport r;
  DuetMethod real{"real", 2, {}, {0.05, 0.8, 250, 0.08, {}, std::nullopt}};
  real.couple = {100, 0.74, 0.47, 2.2, 0.31, 0.022, 0.14, 0.05};
  DuetMethod deaf = real;
  deaf.name = "leader zeroed (baseline 1)";
  deaf.couple.root_distance_median = 5;
  deaf.couple.velocity_coupling = 0.04;
  DuetMethod model = real;
  model.name = "model";
  r.methods = {real, model, deaf};
  std::vector<DuetTarget> t = duet_targets(r);
  ASSERT_EQ(t.size(), 10u);
  for (const DuetTarget& target : t) EXPECT_TRUE(target.met) << target.measure;
  r.methods[1].couple.root_distance_median = 3.0;  // 4x real's
  r.methods[1].couple.root_distance_p95 = 4.5;     // above 2x real's 2.2
  r.methods[1].couple.velocity_coupling = 0.1;     // under half real's
  r.methods[1].follower.skating = 0.57;
  t = duet_targets(r);
  EXPECT_FALSE(t[0].met);
  EXPECT_DOUBLE_EQ(t[0].limit, 1.48);
  EXPECT_FALSE(t[1].met);
  EXPECT_FALSE(t[2].met);
  EXPECT_TRUE(t[3].met);
  EXPECT_FALSE(t[7].met);
  EXPECT_TRUE(t[8].met);  // still nearer than baseline 1
  EXPECT_TRUE(t[9].met);
  r.methods.pop_back();
  EXPECT_EQ(duet_targets(r).size(), 8u);  // without baseline 1, nothing to beat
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
  bad.generation.variations = 0;
  EXPECT_THROW(evaluate_duet(f.model, std::nullopt, f.corpus, bad), ParameterError);
}

}  // namespace
}  // namespace chor::eval
