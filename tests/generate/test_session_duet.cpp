// chor session --mode duet (issue 16): a partner model dances B_i beside the
// artist's A_i over the same frames, B1 facing A1 and each later B where the
// one before it left off; the export is the leader, the partner and the
// couple; replay, choose and the refusals that keep solo and partner models apart.
#include <cmath>
#include <filesystem>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/atomic_file.hpp"
#include "common/errors.hpp"
#include "generate/partner.hpp"
#include "generate/session.hpp"
#include "motion/bvh.hpp"
#include "motion/clip_store.hpp"
#include "motion/couple_clip.hpp"
#include "render/scene.hpp"
#include "salsa_couples.hpp"
#include "session_suite.hpp"

namespace chor::generate {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using test::contains;

// The floor distance between dancer a's root in frame s and dancer b's in frame t.
double root_distance(const Clip& a, std::size_t s, const Clip& b, std::size_t t) {
  const float* p = a.frame(s) + 3 * root_joint(a.skeleton);
  const float* q = b.frame(t) + 3 * root_joint(b.skeleton);
  return std::hypot(p[0] - q[0], p[2] - q[2]);
}

// A partner run briefly trained on two real takes: its dance is poor, its kind and shapes are real.
struct DuetSessionTest : test::SessionSuite<DuetSessionTest> {
  static void SetUpTestSuite() {
    tmp = new test::TempDir;
    const Corpus couples = test::salsa_couples({{"01", "16"}, {"02", "17"}}, 600, 0.5);
    const train::TrainConfig config =
        test::tiny_partner_config({.input = 75, .hidden = 16, .layers = 2, .mixtures = 2}, 20);
    train::train(couples, "couples", config, tmp->path / "partner", false, [](const train::StepReport&) {});
    load_model(tmp->path / "partner");
  }

  // A1 (150 frames of 03) B1 (two variations, seed 5) A2 (120 frames of 18, elsewhere in the room) B2 (seed 6).
  Session four_parts() {
    Session s = create_session(dir(), *model, SessionMode::Duet, test::salsa_phrase("03.bvh", 0, 300));
    continue_model(s, *model, {.frames = 7, .variations = 2, .seed = 5});
    add_human(s, *model, test::salsa_phrase("18.bvh", 200, 440));
    continue_model(s, *model, {.variations = 2, .seed = 6});
    return s;
  }
};

// ------------------------------------------------------------------ library

TEST_F(DuetSessionTest, EachPartnerDancesBesideItsLeaderFrameForFrame) {
  const Session s = four_parts();
  ASSERT_EQ(s.parts.size(), 4u);
  const Clip& a1 = s.parts[0].chosen_clip;
  const Clip& a2 = s.parts[2].chosen_clip;
  ASSERT_EQ(a1.frames(), 150u);
  ASSERT_EQ(a2.frames(), 120u);
  EXPECT_EQ(s.parts[1].frames, 150u) << "B1 has A1's frames, whatever --frames said";
  EXPECT_EQ(s.parts[3].frames, 120u);

  const Settings b1_settings{.frames = 150, .variations = 2, .seed = 5};
  const Clip facing = facing_start(a1, 30);
  const auto b1 = partners(*model, a1, facing, b1_settings);
  EXPECT_EQ(s.parts[1].chosen_clip.positions, b1[0].positions);
  EXPECT_EQ(load_clip(dir() / "parts/B1-var2.json").positions, b1[1].positions);
  EXPECT_EQ(slice_frames(s.parts[1].chosen_clip, 0, 30).positions, facing.positions) << "B1 starts facing A1";

  // B2 starts with B1's last second, standing to A2's first frame as B1 stood to A1's last.
  const Clip& b1_chosen = s.parts[1].chosen_clip;
  const Clip moved = continuing_start(a1, b1_chosen, a2, 30);
  const Clip& b2 = s.parts[3].chosen_clip;
  EXPECT_EQ(slice_frames(b2, 0, 30).positions, moved.positions);
  EXPECT_EQ(b2.positions, partners(*model, a2, moved, {.frames = 120, .variations = 2, .seed = 6})[0].positions);
  const double before = root_distance(b1_chosen, 149, a1, 149), after = root_distance(b2, 29, a2, 0);
  EXPECT_NEAR(after, before, 1e-4);
  EXPECT_GT(root_distance(b2, 29, b1_chosen, 149), 0.5) << "A2 was recorded elsewhere: B2 starts there, not at B1's end";
  EXPECT_FLOAT_EQ(b2.frame(29)[1], b1_chosen.frame(149)[1]) << "heights are kept";

  const json j = manifest();
  EXPECT_EQ(j["mode"], "duet");
  EXPECT_EQ(j["parts"][1]["provenance"]["partner_start"], json({{"from", "facing"}, {"frames", 30}}));
  EXPECT_EQ(j["parts"][3]["provenance"]["partner_start"], json({{"from", "B1"}, {"frames", 30}}));
  EXPECT_EQ(j["parts"][3]["provenance"]["primed_by"], json({"A2"}));
  const Session again = load_session(dir());
  EXPECT_EQ(again.mode, SessionMode::Duet);
  EXPECT_EQ(again.parts[3].generation->partner_start, (PartnerStart{"B1", 30}));
}

TEST_F(DuetSessionTest, TheExportIsTheLeaderThePartnerAndTheCouple) {
  Session s = four_parts();
  add_human(s, *model, test::salsa_phrase("03.bvh", 400, 500));  // A3, no partner yet
  const std::vector<ExportedClip> out = export_piece(s);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[0].clip.name, "leader");
  EXPECT_EQ(out[1].clip.name, "partner");
  EXPECT_EQ(out[0].clip.frames(), 320u);
  EXPECT_EQ(out[1].clip.frames(), 270u);
  ASSERT_EQ(out[1].segments.size(), 2u);
  EXPECT_EQ(out[1].segments[1].id, "B2");
  EXPECT_EQ(out[1].segments[1].begin, 150u);
  EXPECT_EQ(out[1].segments[1].end, 270u);

  const std::optional<ExportedClip> couple = export_couple(s, out);
  ASSERT_TRUE(couple);
  EXPECT_TRUE(is_couple(couple->clip.skeleton));
  ASSERT_EQ(couple->clip.frames(), 270u) << "A3 waits for its partner: the couple is A1 A2 with B1 B2";
  const Clip leader = dancer_of(couple->clip, 0), partner = dancer_of(couple->clip, 1);
  EXPECT_EQ(slice_frames(leader, 0, 150).positions, s.parts[0].chosen_clip.positions);
  EXPECT_EQ(slice_frames(leader, 150, 270).positions, s.parts[2].chosen_clip.positions);
  EXPECT_EQ(slice_frames(partner, 0, 150).positions, s.parts[1].chosen_clip.positions);
  EXPECT_EQ(slice_frames(partner, 150, 270).positions, s.parts[3].chosen_clip.positions);
  ASSERT_EQ(couple->segments.size(), 4u);
  EXPECT_EQ(couple->segments[3].id, "B2");
  EXPECT_EQ(couple->segments[2].begin, couple->segments[3].begin);

  const Session only_a1 = create_session(scratch.path / "a1", *model, SessionMode::Duet, test::salsa_phrase("03.bvh", 0, 100));
  EXPECT_FALSE(export_couple(only_a1, export_piece(only_a1))) << "no couple before B1";
}

TEST_F(DuetSessionTest, ReplayRegeneratesEveryPartnerAndChooseKeepsLaterStartsTrue) {
  Session s = four_parts();
  for (const ReplayResult& r : replay_session(s, *model)) EXPECT_EQ(r.status, ReplayResult::Matches) << r.id << r.detail;
  EXPECT_THROW(choose(s, "B1", 2), ParameterError) << "B2 started from B1 as chosen";
  choose(s, "B2", 2);
  EXPECT_EQ(load_session(dir()).parts[3].chosen, 2);
  // One value of B2's first variation changed: the replay names B2 alone.
  Clip b2 = load_clip(dir() / "parts/B2-var1.json");
  b2.positions[3 * 25 * 60] += 0.01f;
  save_clip(b2, dir() / "parts");
  const std::vector<ReplayResult> results = replay_session(load_session(dir()), *model);
  ASSERT_EQ(results.size(), 4u);
  EXPECT_EQ(results[1].status, ReplayResult::Matches) << results[1].detail;
  EXPECT_EQ(results[3].status, ReplayResult::Differs);
  EXPECT_TRUE(contains(results[3].detail, "B2-var1.json differs from frame 60")) << results[3].detail;
}

TEST_F(DuetSessionTest, SoloAndPartnerModelsStayInTheirModes) {
  const model::Model solo = model::load_run(fs::path(CHOR_SOURCE_DIR) / "models/cmu-dance");
  const PhraseSource a1 = test::salsa_phrase("03.bvh", 0, 300);
  try {
    create_session(dir(), solo, SessionMode::Duet, a1);
    ADD_FAILURE() << "a solo model danced a duet";
  } catch (const ParameterError& e) {
    EXPECT_TRUE(contains(e.what(), "--mode duet: --model")) << e.what();
    EXPECT_TRUE(contains(e.what(), "is a solo model")) << e.what();
  }
  for (SessionMode mode : {SessionMode::Alternating, SessionMode::Reinterpretation}) {
    try {
      create_session(dir(), *model, mode, a1);
      ADD_FAILURE() << "a partner model in " << to_string(mode) << " mode";
    } catch (const ParameterError& e) {
      EXPECT_TRUE(contains(e.what(), "--mode " + to_string(mode) + ": --model")) << e.what();
      EXPECT_TRUE(contains(e.what(), "give --mode duet")) << e.what();
    }
  }
  EXPECT_FALSE(fs::exists(dir() / "session.json"));

  // A session whose run was retrained as the other kind, and a leader too short to dance beside.
  Session s = create_session(dir(), *model, SessionMode::Duet, test::salsa_phrase("03.bvh", 0, 4));
  EXPECT_THROW(continue_model(s, solo, {}), InputError);
  try {
    continue_model(s, *model, {});
    ADD_FAILURE() << "a partner for a 2-frame leader";
  } catch (const ParameterError& e) {
    EXPECT_TRUE(contains(e.what(), "A1's 2 frames are too short")) << e.what();
  }
  EXPECT_EQ(load_session(dir()).parts.size(), 1u);
}

TEST_F(DuetSessionTest, RefusesAHandEditedPartnerStartNamingTheField) {
  four_parts();
  const json good = manifest();
  const std::string field = (dir() / "session.json").string() + ": parts[3].provenance.partner_start";
  for (const json& start : {json({{"from", "facing"}, {"frames", 30}}), json({{"from", "B1"}, {"frames", 12}})}) {
    json j = good;
    j["parts"][3]["provenance"]["partner_start"] = start;
    write_file_atomic(dir() / "session.json", j.dump());
    try {
      load_session(dir());
      ADD_FAILURE() << start.dump();
    } catch (const InputError& e) {
      EXPECT_TRUE(contains(e.what(), field + ": is {from")) << e.what();
      EXPECT_TRUE(contains(e.what(), "B2 starts from B1, 30 frames")) << e.what();
    }
  }
  const auto fails_with = [&](const json& j, const std::string& message) {
    write_file_atomic(dir() / "session.json", j.dump());
    try {
      load_session(dir());
      ADD_FAILURE() << "loaded; wanted " << message;
    } catch (const InputError& e) {
      EXPECT_TRUE(contains(e.what(), message)) << e.what();
    }
  };
  json j = good;
  j["parts"][3]["provenance"].erase("partner_start");
  fails_with(j, "parts[3].provenance.partner_start: missing");
  j = good;
  j["parts"][1]["frames"] = 120;  // a partner shorter than its leader
  j["parts"][1]["provenance"]["frames"] = 120;
  fails_with(j, "parts[1].provenance.frames: is 120; a duet's partner dances A1's 150 frames");
}

// ---------------------------------------------------------------- the CLI

TEST_F(DuetSessionTest, CliDuetEndToEnd) {
  const std::string d = dir().string();
  auto r = test::run_chor("session new " + d + " --model " + run.string() + " --mode duet" + test::phrase_flags("03.bvh", "0-300"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(contains(r.output, "next: B1, the model's partner for A1")) << r.output;
  r = test::run_chor("session continue " + d + " --variations 2 --seed 3");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(contains(r.output, "B1: 2 variation(s) x 150 frames")) << r.output;
  EXPECT_TRUE(test::chor_ok("session choose " + d + " B1 2"));
  EXPECT_TRUE(test::chor_ok("session add " + d + test::phrase_flags("18.bvh", "200-440")));
  r = test::run_chor("session continue " + d + " --frames 50");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_TRUE(contains(r.output, "--frames: a duet's partner dances as long as its leader")) << r.output;
  EXPECT_TRUE(test::chor_ok("session continue " + d));
  r = test::run_chor("session list " + d);
  EXPECT_TRUE(contains(r.output, "(duet;")) << r.output;
  EXPECT_TRUE(contains(r.output, "variation 2 of 2, seed 3, dancing with A1, starting facing it (30 frames)"))
      << r.output;
  EXPECT_TRUE(contains(r.output, "dancing with A2, starting where B1 left off (30 frames)")) << r.output;

  const fs::path out = scratch.path / "out";
  r = test::run_chor("session export " + d + " -o " + out.string() + " --format bvh,npy");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(contains(r.output, "wrote couple (270 frames, 9.0 s: A1 B1 A2 B2)")) << r.output;
  EXPECT_EQ(read_bvh(out / "leader.bvh").frames(), 270u);
  EXPECT_EQ(read_bvh(out / "partner.bvh").frames(), 270u);
  const Clip couple = load_clip(out / "couple.json");
  EXPECT_EQ(couple.frames(), 270u);
  EXPECT_EQ(couple.joints(), 50u);
  EXPECT_EQ(dancer_of(couple, 1).positions, load_clip(out / "partner.json").positions);
  EXPECT_FALSE(fs::exists(out / "couple.bvh")) << "BVH holds one body";
  const json exported = json::parse(read_file(out / "export.json"));
  EXPECT_EQ(exported["mode"], "duet");
  ASSERT_EQ(exported["outputs"].size(), 3u);
  EXPECT_EQ(exported["outputs"][2]["name"], "couple");
  EXPECT_EQ(exported["outputs"][1]["parts"][1], json({{"id", "B2"}, {"frames", {150, 270}}}));
  std::vector<std::string> notes;  // chor render draws the export and the session as two figures, once each
  EXPECT_EQ(render::load_scene({{out, {}}}, {}, notes).figures.size(), 2u);
  EXPECT_EQ(render::load_scene({{dir(), {}}}, {}, notes).figures.size(), 2u);
  r = test::run_chor("session replay " + d);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(contains(r.output, "reproduces (4 parts)")) << r.output;
}

TEST_F(DuetSessionTest, CliRefusesTheWrongKindOfModelForTheMode) {
  const std::string solo = std::string(CHOR_SOURCE_DIR) + "/models/cmu-dance";
  const std::string d = dir().string();
  auto r = test::run_chor("session new " + d + " --model " + solo + " --mode duet" + test::phrase_flags("03.bvh", "0-300"));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_TRUE(contains(r.output, "--mode duet: --model " + solo + " is a solo model")) << r.output;
  r = test::run_chor("session new " + d + " --model " + run.string() + " --mode alternating" +
               test::phrase_flags("03.bvh", "0-300"));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_TRUE(contains(r.output, "is a partner model")) << r.output;
  EXPECT_FALSE(fs::exists(dir() / "session.json"));
}

}  // namespace
}  // namespace chor::generate
