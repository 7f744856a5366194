// A partner model end to end (issue 16): trained on real salsa couples, it
// reads the leader beside its own frames, and generation dances a follower
// for the leader's whole length.
#include <algorithm>
#include <cmath>
#include <fstream>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/errors.hpp"
#include "eval/couple.hpp"
#include "generate/partner.hpp"
#include "motion/corpus.hpp"
#include "motion/couple_clip.hpp"
#include "motion/import.hpp"
#include "train/trainer.hpp"
#include "salsa_couples.hpp"
#include "shared_fixture.hpp"
#include "tiny_run.hpp"

namespace chor::train {
namespace {

namespace fs = std::filesystem;

TrainConfig partner_config(long steps, bool zeroed) {
  TrainConfig c = test::tiny_partner_config({.input = 75, .hidden = 64, .layers = 2, .mixtures = 4}, steps);
  c.partner->leader_zeroed = zeroed;
  c.seq = 32;
  c.batch = 16;
  c.log_every = 50;
  c.val_windows = 32;
  return c;
}

// Four real takes as couples (whole takes are held out), the partner and its
// baseline 1 (the same model never hearing the leader), trained alike: built
// once a build, shared by every test here.
const fs::path& fixture() {
  static const fs::path dir = test::shared_fixture("partner-training", [](const fs::path& d) {
    const Corpus corpus = test::salsa_couples({{"01", "16"}, {"02", "17"}, {"03", "18"}, {"04", "19"}}, SIZE_MAX, 0.25);
    save_corpus(corpus, d / "couples", false);
    train(corpus, "couples", partner_config(300, false), d / "partner", false, [](const StepReport&) {});
    train(corpus, "couples", partner_config(300, true), d / "zeroed", false, [](const StepReport&) {});
    return true;
  });
  return dir;
}

const Corpus& couples() {
  static const Corpus corpus = load_corpus(fixture() / "couples");
  return corpus;
}

// The trained runs: "partner" and "zeroed".
fs::path trained(const std::string& run) { return fixture() / run; }

double validation_nll(const std::string& run) {
  return nlohmann::json::parse(std::ifstream(trained(run) / "metrics.json")).at("model").at("val_nll").get<double>();
}

// The partner dances differently with another leader; baseline 1, which never hears it, does not.
TEST(PartnerTraining, ThePartnerListensToItsLeaderAndBaselineOneDoesNot) {
  fmt::print("  validation NLL/frame after 300 steps: leader observed {:.2f}, zeroed (baseline 1) {:.2f}\n",
             validation_nll("partner"), validation_nll("zeroed"));
  const Clip one = slice_frames(dancer_of(couples().clips[0].clip, 0), 0, 120);
  // The same leader up to the partner's start, another take's leader after it.
  Clip other = one;
  const Clip elsewhere = dancer_of(couples().clips[1].clip, 0);
  const std::size_t values = one.joints() * 3;
  std::copy(elsewhere.frame(31), elsewhere.frame(120), other.positions.begin() + 31 * values);
  const Clip start = generate::facing_start(one, 30);
  generate::Settings s;
  s.seed = 7;
  for (const char* run : {"partner", "zeroed"}) {
    const model::Model m = model::load_run(trained(run));
    const Clip with_one = generate::partners(m, one, start, s)[0];
    const Clip with_other = generate::partners(m, other, start, s)[0];
    if (m.partner->leader_zeroed) EXPECT_EQ(with_one.positions, with_other.positions) << run;
    else EXPECT_NE(with_one.positions, with_other.positions) << run;
  }
}

// The leader `from` frame on, moved `dx` metres along X at once.
Clip moved_leader(const Clip& leader, std::size_t from, float dx) {
  Clip out = leader;
  for (std::size_t v = from * leader.joints() * 3; v < out.positions.size(); v += 3) out.positions[v] += dx;
  return out;
}

double final_root_distance(const Clip& a, const Clip& b) {
  const float *p = a.frame(a.frames() - 1), *q = b.frame(b.frames() - 1);
  return std::hypot(p[0] - q[0], p[2] - q[2]);
}

// --follower-root leader: where the follower stands is its offset from the
// leader, so it goes where the leader goes, however far; placed from the
// leader's first position (baseline 1) or integrated, it stays behind.
TEST(PartnerTraining, AFollowerPlacedFromItsLeaderGoesWhereTheLeaderGoes) {
  test::TempDir dir;
  for (const bool zeroed : {false, true}) {
    TrainConfig c = partner_config(150, zeroed);
    c.partner->root_from_leader = true;
    c.model.input = 77;  // the follower's frame and its floor offset from the leader
    train(couples(), "couples", c, dir.path / (zeroed ? "zeroed" : "placed"), false, [](const StepReport&) {});
  }
  const Clip leader = moved_leader(slice_frames(dancer_of(couples().clips[0].clip, 0), 0, 150), 60, 20.f);
  const Clip start = generate::facing_start(leader, 30);
  generate::Settings s;
  s.seed = 3;
  s.rigid = true;
  s.sampling = generate::verb_sampling();
  s.reach = 0;  // nothing draws the integrated one back (APartnerLeftBehindIsDrawnBackToItsLeader)
  const auto distance = [&](const fs::path& run) {
    const model::Model m = model::load_run(run);
    return final_root_distance(leader, generate::partners(m, leader, start, s)[0]);
  };
  const double placed = distance(dir.path / "placed"), zeroed = distance(dir.path / "zeroed");
  const double integrated = distance(trained("partner"));
  fmt::print("  from a leader moved 20 m: placed {:.2f} m, placed from its first root {:.2f}, integrated {:.2f}\n",
             placed, zeroed, integrated);
  EXPECT_LT(placed, 5.0);
  EXPECT_GT(zeroed, 15.0);
  EXPECT_GT(integrated, 15.0);
  EXPECT_TRUE(model::load_run(dir.path / "placed").partner->root_from_leader);
  EXPECT_FALSE(model::load_run(trained("partner")).partner->root_from_leader);
}

// --follower-velocity leader: the follower steps as its leader steps unless it
// predicts otherwise, so a leader moved 20 m at once takes it along.
TEST(PartnerTraining, AFollowerMovingWithItsLeaderIsTakenAlongByIt) {
  test::TempDir dir;
  TrainConfig c = partner_config(150, false);
  c.partner->velocity_from_leader = true;
  train(couples(), "couples", c, dir.path / "relative", false, [](const StepReport&) {});
  const model::Model m = model::load_run(dir.path / "relative");
  EXPECT_TRUE(m.partner->velocity_from_leader);
  const Clip leader = moved_leader(slice_frames(dancer_of(couples().clips[0].clip, 0), 0, 150), 60, 20.f);
  generate::Settings s;
  s.seed = 3;
  s.rigid = true;
  s.sampling = generate::verb_sampling();
  const Clip partner = generate::partners(m, leader, generate::facing_start(leader, 30), s)[0];
  const double apart = final_root_distance(leader, partner);
  fmt::print("  from a leader moved 20 m: moving with it {:.2f} m apart\n", apart);
  EXPECT_LT(apart, 5.0);  // integrated alone, it stays behind (AFollowerPlacedFromItsLeaderGoesWhereTheLeaderGoes)
}

// A partner that strays beyond its model's reach (the training couples' 75th
// percentile distance) is drawn back: a leader moved 20 m at once is followed.
TEST(PartnerTraining, APartnerLeftBehindIsDrawnBackToItsLeader) {
  const model::Model m = model::load_run(trained("partner"));
  ASSERT_TRUE(m.partner);
  EXPECT_GT(m.partner->reach_m, 0.3);
  EXPECT_LT(m.partner->reach_m, 1.9);
  const Clip leader = moved_leader(slice_frames(dancer_of(couples().clips[0].clip, 0), 0, 150), 60, 20.f);
  generate::Settings s;
  s.seed = 3;
  s.rigid = true;
  s.sampling = generate::verb_sampling();
  const Clip start = generate::facing_start(leader, 30);
  const double drawn = final_root_distance(leader, generate::partners(m, leader, start, s)[0]);
  s.reach = 0;
  const double left = final_root_distance(leader, generate::partners(m, leader, start, s)[0]);
  fmt::print("  from a leader moved 20 m: drawn back within {:.2f} m, {:.2f} m apart; left to stray, {:.2f}\n",
             m.partner->reach_m, drawn, left);
  EXPECT_GT(left, 15.0);
  EXPECT_LT(drawn, 12.0);  // 90 frames at a hundredth of the excess each: 19 m -> 8 m beyond reach
  s.reach = -1;
  EXPECT_THROW(s.validate(), ParameterError);
}

TEST(PartnerTraining, TheRunSaysItIsAPartnerOnOneDancersBody) {
  const model::Model m = model::load_run(trained("partner"));
  ASSERT_TRUE(m.partner);
  EXPECT_FALSE(m.partner->leader_zeroed);
  EXPECT_TRUE(m.skeleton.same_joints(kinect25_skeleton()));
  EXPECT_EQ(m.network.config.at("kind"), "partner");
  EXPECT_EQ(m.normalization.mean.size(), 150u);
  EXPECT_TRUE(model::load_run(trained("zeroed")).partner->leader_zeroed);
}

TEST(PartnerTraining, APartnerIsDancedForTheLeadersWholeLength) {
  const model::Model m = model::load_run(trained("partner"));
  const Clip leader = slice_frames(dancer_of(couples().clips[0].clip, 0), 0, 300);
  const Clip start = generate::facing_start(leader, 30);
  generate::Settings s;
  s.variations = 2;
  s.rigid = true;
  s.sampling = generate::verb_sampling();
  const std::vector<Clip> partners = generate::partners(m, leader, start, s);
  ASSERT_EQ(partners.size(), 2u);
  for (const Clip& p : partners) {
    ASSERT_EQ(p.frames(), leader.frames());
    EXPECT_EQ(slice_frames(p, 0, 30).positions, start.positions);
    for (float v : p.positions) ASSERT_TRUE(std::isfinite(v));
    const eval::CoupleStats stats = eval::couple_stats(leader, p, "partner");
    fmt::print("  root distance {:.2f} m (5-95 % {:.2f}-{:.2f}), interpenetrating {:.1f} % of frames\n",
               stats.root_distance_median, stats.root_distance_p5, stats.root_distance_p95,
               100 * stats.interpenetration);
    EXPECT_LT(stats.root_distance_p95, 5.0);  // it stays near its leader
  }
  EXPECT_NE(partners[0].positions, partners[1].positions);
}

TEST(PartnerTraining, EachKindOfModelRefusesTheOthersGeneration) {
  const model::Model partner = model::load_run(trained("partner"));
  const Clip leader = slice_frames(dancer_of(couples().clips[0].clip, 0), 0, 60);
  EXPECT_THROW(generate::continuations(partner, leader, {}), ParameterError);
  model::Model solo = partner;
  solo.partner.reset();
  EXPECT_THROW(generate::partners(solo, leader, generate::facing_start(leader, 10), {}), ParameterError);
  EXPECT_THROW(generate::partners(partner, leader, slice_frames(leader, 0, 60), {}), ParameterError);
}

TEST(PartnerTraining, TheStartFacesTheLeaderOneMetreAway) {
  const Clip leader = slice_frames(dancer_of(couples().clips[0].clip, 0), 0, 60);
  const Clip start = generate::facing_start(leader, 30);
  ASSERT_EQ(start.frames(), 30u);
  const float* l = leader.frame(0);
  const float* s = start.frame(0);
  EXPECT_NEAR(std::hypot(l[0] - s[0], l[2] - s[2]), generate::kPartnerStartDistance, 1e-4);
  // Half a turn: the start's left hip is where the leader's right would be, mirrored through the centre.
  const std::size_t hip_left = 12, hip_right = 16;
  const double lx = l[3 * hip_left] - l[3 * hip_right], sx = s[3 * hip_left] - s[3 * hip_right];
  const double lz = l[3 * hip_left + 2] - l[3 * hip_right + 2], sz = s[3 * hip_left + 2] - s[3 * hip_right + 2];
  EXPECT_NEAR(sx, -lx, 1e-5);
  EXPECT_NEAR(sz, -lz, 1e-5);
  EXPECT_EQ(start.frame(0)[1], l[1]);  // heights stay
}

}  // namespace
}  // namespace chor::train
