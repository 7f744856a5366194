// chor session: both modes end to end (library and CLI), survival across
// restarts, provenance, replay, refusals, and that a failed step leaves the
// session on disk as it was.
#include <omp.h>

#include <filesystem>
#include <functional>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/atomic_file.hpp"
#include "common/errors.hpp"
#include "generate/session.hpp"
#include "motion/bones.hpp"
#include "session_suite.hpp"
#include "motion/bvh.hpp"
#include "motion/clip_store.hpp"
#include "motion/kinect_csv.hpp"
#include "test_util.hpp"

namespace chor::generate {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using test::chor_ok;
using test::run_chor;
using test::contains;
using test::phrase_flags;
using test::salsa;
using test::salsa_phrase;

// The clips' frames one after the other.
Clip joined(const std::vector<const Clip*>& clips) {
  Clip out = *clips.front();
  out.confidence.clear();
  for (std::size_t i = 1; i < clips.size(); ++i)
    out.positions.insert(out.positions.end(), clips[i]->positions.begin(), clips[i]->positions.end());
  return out;
}

const char* kStickBvh =
    "HIERARCHY\nROOT a\n{\n OFFSET 0 0 0\n CHANNELS 3 Xposition Yposition Zposition\n End Site\n {\n OFFSET 0 1 0\n"
    " }\n}\nMOTION\nFrames: 3\nFrame Time: 0.033333\n0 0 0\n1 0 0\n2 0 0\n";

struct SessionTest : test::SessionSuite<SessionTest> {
  static void SetUpTestSuite() {
    tmp = new test::TempDir;
    load_model(test::train_tiny_run(tmp->path, true));
  }

  Session start(SessionMode mode) { return create_session(dir(), *model, mode, salsa_phrase("02.bvh", 100, 400)); }

  // A1 (150 frames) B1 (30, two variations, seed 5) A2 (100) B2 (20, two variations, seed 6).
  Session four_parts(SessionMode mode) {
    Session s = start(mode);
    continue_model(s, *model, {.frames = 30, .variations = 2, .seed = 5});
    add_human(s, *model, salsa_phrase("03.bvh", 0, 200));
    continue_model(s, *model, {.frames = 20, .variations = 2, .seed = 6});
    return s;
  }
};

// ------------------------------------------------------------------ library

TEST_F(SessionTest, AlternatingEachBContinuesThePieceSoFar) {
  const Session s = four_parts(SessionMode::Alternating);
  ASSERT_EQ(s.parts.size(), 4u);
  const std::vector<std::string> ids = {"A1", "B1", "A2", "B2"};
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(s.parts[i].id, ids[i]);
    EXPECT_EQ(s.parts[i].kind, i % 2 ? PartKind::Model : PartKind::Human);
  }
  EXPECT_EQ(s.parts[0].frames, 150u) << "frames 100-400 of a 60 fps take, at the model's 30";
  EXPECT_EQ(s.parts[2].frames, 100u);
  EXPECT_EQ(s.parts[3].frames, 20u);
  const Clip& a1 = s.parts[0].chosen_clip;
  EXPECT_EQ(a1.positions, read_prime(*model, salsa("02.bvh"), {100, 400}, test::salsa_options()).positions);

  const auto b1 = continuations(*model, a1, {.frames = 30, .variations = 2, .seed = 5});
  EXPECT_EQ(s.parts[1].chosen_clip.positions, b1[0].positions);
  EXPECT_EQ(load_clip(dir() / "parts/B1-var2.json").positions, b1[1].positions);
  const Clip piece = joined({&a1, &s.parts[1].chosen_clip, &s.parts[2].chosen_clip});
  const auto b2 = continuations(*model, piece, {.frames = 20, .variations = 2, .seed = 6});
  EXPECT_EQ(s.parts[3].chosen_clip.positions, b2[0].positions) << "B2 continues A1 B1 A2";
  EXPECT_NE(s.parts[3].chosen_clip.positions,
            continuations(*model, s.parts[2].chosen_clip, {.frames = 20, .variations = 2, .seed = 6})[0].positions);

  const std::vector<ExportedClip> out = export_piece(s);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].clip.name, "piece");
  EXPECT_EQ(out[0].clip.frames(), 300u);
  EXPECT_EQ(out[0].clip.positions, joined({&a1, &s.parts[1].chosen_clip, &s.parts[2].chosen_clip,
                                           &s.parts[3].chosen_clip}).positions);
  ASSERT_EQ(out[0].segments.size(), 4u);
  EXPECT_EQ(out[0].segments[2].id, "A2");
  EXPECT_EQ(out[0].segments[2].begin, 180u);
  EXPECT_EQ(out[0].segments[2].end, 280u);
}

TEST_F(SessionTest, ReinterpretationPrimesEachBWithTheLatestAAlone) {
  const Session s = four_parts(SessionMode::Reinterpretation);
  const auto b2 = continuations(*model, s.parts[2].chosen_clip, {.frames = 20, .variations = 2, .seed = 6});
  EXPECT_EQ(s.parts[3].chosen_clip.positions, b2[0].positions) << "B2 continues A2 only";
  EXPECT_EQ(s.parts[3].generation->primed_by, std::vector<std::string>{"A2"});
  EXPECT_EQ(s.parts[3].generation->prime_frames, 100u);

  const std::vector<ExportedClip> out = export_piece(s);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[0].clip.name, "human");
  EXPECT_EQ(out[0].clip.positions, joined({&s.parts[0].chosen_clip, &s.parts[2].chosen_clip}).positions);
  EXPECT_EQ(out[1].clip.name, "model");
  EXPECT_EQ(out[1].clip.positions, joined({&s.parts[1].chosen_clip, &s.parts[3].chosen_clip}).positions);
  EXPECT_EQ(out[1].segments[1].id, "B2");
  EXPECT_EQ(out[1].segments[1].begin, 30u);
}

TEST_F(SessionTest, KinectPhrasesKeepTheirTrackingStatesWhereEveryPartHasThem) {
  const std::string kinect = test::shared_data("kinect-v2/Ges01_wavehand.csv").string();
  Session s = create_session(dir(), *model, SessionMode::Reinterpretation, {kinect, {0, 60}, {}, "cm", {}});
  continue_model(s, *model, {.frames = 10});
  add_human(s, *model, {kinect, {60, 120}, {}, "cm", {}});
  ASSERT_FALSE(s.parts[0].chosen_clip.confidence.empty()) << "a Kinect recording has tracking states";
  const std::vector<ExportedClip> out = export_piece(s);
  EXPECT_EQ(out[0].clip.confidence.size(), 120u * 25) << "the artist's parts, both tracked";
  EXPECT_TRUE(out[1].clip.confidence.empty()) << "generated frames have none";
}

TEST_F(SessionTest, ASessionSurvivesARestart) {
  Session s = four_parts(SessionMode::Alternating);
  choose(s, "B2", 2);
  const Session again = load_session(dir());
  EXPECT_EQ(session_to_json(again), session_to_json(s));
  ASSERT_EQ(again.parts.size(), 4u);
  EXPECT_EQ(again.parts[3].chosen, 2);
  for (std::size_t i = 0; i < 4; ++i) EXPECT_EQ(again.parts[i].chosen_clip.positions, s.parts[i].chosen_clip.positions);
  // And it goes on from where it was.
  Session more = load_session(dir());
  add_human(more, *model, salsa_phrase("04.bvh", 0, 100));
  EXPECT_EQ(load_session(dir()).parts.back().id, "A3");
}

TEST_F(SessionTest, EveryPartRecordsItsProvenance) {
  four_parts(SessionMode::Alternating);
  const json j = manifest();
  EXPECT_EQ(j["format"], "chor.session");
  EXPECT_EQ(j["version"], 1);
  EXPECT_EQ(j["mode"], "alternating");
  const json& a1 = j["parts"][0];
  EXPECT_EQ(a1["clip"], "parts/A1.json");
  EXPECT_EQ(a1["provenance"]["path"], fs::absolute(salsa("02.bvh")).lexically_normal().string());
  EXPECT_EQ(a1["provenance"]["range"], json({100, 400}));
  EXPECT_EQ(a1["provenance"]["import"]["fps_in"], json({"60"}));
  EXPECT_EQ(a1["provenance"]["import"]["units"], "cm");
  EXPECT_TRUE(a1["provenance"]["import"]["joint_map"].is_null());

  const json& b1 = j["parts"][1];
  const json& g = b1["provenance"];
  EXPECT_EQ(g["model"]["run"], fs::absolute(run).lexically_normal().string());
  EXPECT_EQ(g["model"]["checkpoint"], "best");
  EXPECT_EQ(g["model"]["step"], model->network.step);
  EXPECT_EQ(g["model"]["parameters"].get<std::string>().size(), 16u);
  EXPECT_EQ(g["primed_by"], json({"A1"}));
  EXPECT_EQ(g["prime_frames"], 150);
  EXPECT_EQ(g["frames"], 30);
  EXPECT_EQ(g["variations"], 2);
  EXPECT_EQ(g["seed"], 5);
  EXPECT_EQ(g["sampling"]["temperature"], 1.0);
  EXPECT_EQ(g["sampling"]["most_likely"], false);
  EXPECT_EQ(g["compute"]["threads"], omp_get_max_threads());
  EXPECT_EQ(b1["chosen"], 1);
  ASSERT_EQ(b1["candidates"].size(), 2u);
  EXPECT_EQ(b1["candidates"][1]["clip"], "parts/B1-var2.json");
  EXPECT_EQ(b1["candidates"][1]["variation"], 2);
  EXPECT_EQ(b1["candidates"][1]["sampler_seed"], variation_seed(5, 1));
  EXPECT_EQ(j["parts"][3]["provenance"]["primed_by"], json({"A1", "B1", "A2"}));
  EXPECT_EQ(j["parts"][3]["provenance"]["prime_frames"], 280);
  EXPECT_EQ(load_clip(dir() / "parts/A1.json").source.path, salsa("02.bvh"));
}

TEST_F(SessionTest, ChoosePutsAnotherVariationInThePieceWithinBounds) {
  Session s = start(SessionMode::Alternating);
  continue_model(s, *model, {.frames = 10, .variations = 3});
  choose(s, "B1", 3);
  EXPECT_EQ(s.parts[1].chosen_clip.positions, load_clip(dir() / "parts/B1-var3.json").positions);
  EXPECT_EQ(manifest()["parts"][1]["chosen"], 3);
  const std::string before = manifest_text();
  for (auto [part, k] : std::vector<std::pair<std::string, int>>{{"B1", 4}, {"B1", 0}, {"A1", 1}, {"B7", 1}})
    EXPECT_THROW(choose(s, part, k), ParameterError) << part << " " << k;
  EXPECT_EQ(manifest_text(), before);
  EXPECT_EQ(s.parts[1].chosen, 3);
  // Once B2 continues the piece with B1's variation 3, B1 stays as it is.
  add_human(s, *model, salsa_phrase("03.bvh", 0, 200));
  continue_model(s, *model, {.frames = 10});
  EXPECT_THROW(choose(s, "B1", 1), ParameterError);
  EXPECT_EQ(s.parts[1].chosen, 3);
}

TEST_F(SessionTest, ReinterpretedPartsCanBeChosenAfterwards) {
  Session s = four_parts(SessionMode::Reinterpretation);
  choose(s, "B1", 2);  // B2 continues A2 alone, so B1's choice is free
  EXPECT_EQ(load_session(dir()).parts[1].chosen, 2);
}

TEST_F(SessionTest, ReplayRegeneratesEveryPartBitForBit) {
  four_parts(SessionMode::Alternating);
  const Session s = load_session(dir());
  for (const ReplayResult& r : replay_session(s, *model))
    EXPECT_EQ(r.status, ReplayResult::Matches) << r.id << ": " << r.detail;

  // One value of a variation that is not chosen, changed by a micrometre.
  Clip var2 = load_clip(dir() / "parts/B1-var2.json");
  var2.positions[7 * 75 + 4] += 1e-6f;
  save_clip(var2, dir() / "parts");
  const auto results = replay_session(load_session(dir()), *model);
  ASSERT_EQ(results.size(), 4u);
  EXPECT_EQ(results[0].status, ReplayResult::Matches);
  EXPECT_EQ(results[1].status, ReplayResult::Differs);
  EXPECT_TRUE(contains(results[1].detail, "B1-var2.json differs from frame 7")) << results[1].detail;
  EXPECT_EQ(results[3].status, ReplayResult::Matches);
}

// --hold-bones is part of a model part's settings: recorded, and replayed.
TEST_F(SessionTest, HeldBonesAreRecordedAndReplayed) {
  Session s = start(SessionMode::Alternating);
  continue_model(s, *model, {.frames = 40, .variations = 2, .seed = 5, .hold_bones = true});
  EXPECT_EQ(manifest()["parts"][1]["provenance"]["hold_bones"], true);
  const std::vector<double> lengths = median_bone_lengths(load_clip(dir() / "parts/A1.json"));
  const Clip b1 = load_clip(dir() / "parts/B1-var1.json");
  const std::vector<double> last = bone_lengths(b1.skeleton, b1.frame(b1.frames() - 1));
  for (std::size_t j = 0; j < lengths.size(); ++j) EXPECT_NEAR(last[j], lengths[j], 1e-4) << "joint " << j;
  for (const ReplayResult& r : replay_session(load_session(dir()), *model))
    EXPECT_EQ(r.status, ReplayResult::Matches) << r.id << ": " << r.detail;
  // The same part without holding differs: replay really uses the recorded setting.
  json j = manifest();
  j["parts"][1]["provenance"]["hold_bones"] = false;
  write_file_atomic(dir() / "session.json", j.dump(1));
  EXPECT_EQ(replay_session(load_session(dir()), *model)[1].status, ReplayResult::Differs);
}

// --plant-feet likewise; sessions written before it read as off.
TEST_F(SessionTest, PlantedFeetAreRecordedAndReplayed) {
  Session s = start(SessionMode::Alternating);
  continue_model(s, *model, {.frames = 40, .variations = 2, .seed = 5, .rigid = true, .plant_feet = true});
  EXPECT_EQ(manifest()["parts"][1]["provenance"]["plant_feet"], true);
  for (const ReplayResult& r : replay_session(load_session(dir()), *model))
    EXPECT_EQ(r.status, ReplayResult::Matches) << r.id << ": " << r.detail;
  json j = manifest();
  j["parts"][1]["provenance"].erase("plant_feet");
  write_file_atomic(dir() / "session.json", j.dump(1));
  EXPECT_EQ(replay_session(load_session(dir()), *model)[1].status, ReplayResult::Differs);
  j["parts"][1]["provenance"]["plant_feet"] = "yes";
  write_file_atomic(dir() / "session.json", j.dump(1));
  EXPECT_THROW(load_session(dir()), InputError);
}

TEST_F(SessionTest, ReplayNamesOtherWeightsAndGoneSources) {
  const fs::path copy = scratch.path / "phrase.bvh";
  fs::copy_file(salsa("02.bvh"), copy);
  Session s = create_session(dir(), *model, SessionMode::Reinterpretation, {copy, {0, 100}, {"60"}, "cm", {}});
  continue_model(s, *model, {.frames = 10});
  fs::remove(copy);
  json j = manifest();
  j["parts"][1]["provenance"]["model"]["parameters"] = "0123456789abcdef";
  write_file_atomic(dir() / "session.json", j.dump());
  const auto results = replay_session(load_session(dir()), *model);
  EXPECT_EQ(results[0].status, ReplayResult::Unchecked);
  EXPECT_TRUE(contains(results[0].detail, "phrase.bvh is gone")) << results[0].detail;
  EXPECT_EQ(results[1].status, ReplayResult::Differs);
  EXPECT_TRUE(contains(results[1].detail, "parameters 0123456789abcdef")) << results[1].detail;
}

// A hand-edited session.json: each edit is refused naming the file and the field.
TEST_F(SessionTest, RefusesNonsenseManifestsNamingTheField) {
  four_parts(SessionMode::Alternating);
  const std::string original = manifest_text();
  const std::string file = (dir() / "session.json").string();
  struct Case {
    std::string field;
    std::function<void(json&)> edit;
  };
  const std::vector<Case> cases = {
      {"format", [](json& j) { j["format"] = "chor.clip"; }},
      {"version", [](json& j) { j["version"] = 2; }},
      {"mode", [](json& j) { j["mode"] = "canon"; }},
      {"parts[1].provenance.partner_start", [](json& j) { j["mode"] = "duet"; }},  // a solo B1 has none
      {"parts[1].provenance.partner_start",
       [](json& j) { j["parts"][1]["provenance"]["partner_start"] = {{"from", "facing"}, {"frames", 30}}; }},
      {"model.checkpoint", [](json& j) { j["model"]["checkpoint"] = "worst"; }},
      {"parts", [](json& j) { j["parts"] = json::array(); }},
      {"parts[1].id", [](json& j) { std::swap(j["parts"][1], j["parts"][2]); }},
      {"parts[2].id", [](json& j) { j["parts"][2]["id"] = "B2"; }},
      {"parts[2].kind", [](json& j) { j["parts"][2]["kind"] = "model"; }},
      {"parts[1].chosen", [](json& j) { j["parts"][1]["chosen"] = 3; }},
      {"parts[1].chosen", [](json& j) { j["parts"][1]["chosen"] = "2"; }},
      {"parts[1].chosen", [](json& j) { j["parts"][1]["chosen"] = 4294967297ull; }},  // 2^32 + 1 must not wrap to 1
      {"parts[0].clip", [](json& j) { j["parts"][0]["clip"] = "../../elsewhere/A1.json"; }},
      {"parts[3].candidates[1].clip", [](json& j) { j["parts"][3]["candidates"][1]["clip"] = "parts/B2-var9.json"; }},
      {"parts[3].candidates[1].variation", [](json& j) { j["parts"][3]["candidates"][1]["variation"] = 1; }},
      {"parts[0].frames", [](json& j) { j["parts"][0]["frames"] = 151; }},
      {"parts[1].provenance.frames", [](json& j) { j["parts"][1]["frames"] = 31; }},
      {"parts[3].provenance.primed_by", [](json& j) { j["parts"][3]["provenance"]["primed_by"] = {"A2"}; }},
      {"parts[1].provenance.seed", [](json& j) { j["parts"][1]["provenance"]["seed"] = -1; }},
      {"parts[1].provenance", [](json& j) { j["parts"][1]["provenance"]["sampling"]["temperature"] = 0; }},
      {"parts[1].provenance",
       [](json& j) { j["parts"][1]["provenance"]["sampling"]["sigma_schedule"] = json::parse("[[5, 1], [1, 1]]"); }},
      {"parts[1].provenance.sampling.sigma_schedule",
       [](json& j) { j["parts"][1]["provenance"]["sampling"]["sigma_schedule"] = "0:1"; }},
      {"parts[0].provenance.import", [](json& j) { j["parts"][0]["provenance"].erase("import"); }},
      {"parts[0].provenance.import", [](json& j) { j["parts"][0]["provenance"]["import"]["units"] = "furlong"; }},
  };
  for (const Case& c : cases) {
    json j = json::parse(original);
    c.edit(j);
    write_file_atomic(dir() / "session.json", j.dump(1));
    try {
      load_session(dir());
      ADD_FAILURE() << "accepted an edit of " << c.field;
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), file);
      EXPECT_EQ(e.field(), c.field) << e.what();
    }
  }
  write_file_atomic(dir() / "session.json", "{\"format\": \"chor.session\", ");
  try {
    load_session(dir());
    ADD_FAILURE() << "accepted broken JSON";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), file);
    EXPECT_TRUE(contains(e.what(), "not valid JSON")) << e.what();
  }
  write_file_atomic(dir() / "session.json", original);
  fs::rename(dir() / "parts/A2.json", scratch.path / "A2.json");
  try {
    load_session(dir());
    ADD_FAILURE() << "accepted a missing part file";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "parts[2].clip");
    EXPECT_TRUE(contains(e.what(), "A2.json is missing")) << e.what();
  }
  EXPECT_THROW(load_session(scratch.path / "nothing"), InputError);
}

TEST_F(SessionTest, RefusesBadPhrasesAndStepsOutOfTurn) {
  EXPECT_THROW(create_session(dir(), *model, SessionMode::Alternating, salsa_phrase("02.bvh", 0, 1)), InputError)
      << "one frame";
  EXPECT_THROW(create_session(dir(), *model, SessionMode::Alternating, salsa_phrase("02.bvh", 100, 99999)),
               ParameterError);
  const fs::path stick = scratch.file("stick.bvh", kStickBvh);
  try {
    create_session(dir(), *model, SessionMode::Alternating, {stick, {}, {}, "cm", {}});
    ADD_FAILURE() << "a two-joint phrase on a kinect25 model";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "skeleton");
  }
  EXPECT_FALSE(fs::exists(dir() / "session.json")) << "no session from a refused phrase";

  Session s = start(SessionMode::Alternating);
  const std::string a1_only = manifest_text();
  EXPECT_THROW(start(SessionMode::Alternating), ParameterError) << "the folder holds a session";
  EXPECT_THROW(add_human(s, *model, salsa_phrase("03.bvh", 0, 200)), ParameterError) << "B1 comes next";
  EXPECT_THROW(continue_model(s, *model, {.frames = 0}), ParameterError);
  EXPECT_THROW(continue_model(s, *model, {.frames = 10, .sampling = {.temperature = -1}}), ParameterError);
  EXPECT_EQ(manifest_text(), a1_only);
  continue_model(s, *model, {.frames = 10});
  const std::string with_b1 = manifest_text();
  EXPECT_THROW(continue_model(s, *model, {.frames = 10}), ParameterError) << "A2 comes next";
  EXPECT_THROW(add_human(s, *model, salsa_phrase("03.bvh", 0, 1)), InputError);
  EXPECT_THROW(add_human(s, *model, {stick, {}, {}, "cm", {}}), InputError);
  EXPECT_EQ(manifest_text(), with_b1);
  EXPECT_EQ(s.parts.size(), 2u);

  json j = manifest();
  j["model"]["run"] = (scratch.path / "no-such-run").string();
  write_file_atomic(dir() / "session.json", j.dump());
  EXPECT_THROW(load_session_model(load_session(dir())), InputError) << "an unreadable model";
}

TEST_F(SessionTest, AFailedStepLeavesTheManifestIntact) {
  Session s = start(SessionMode::Alternating);
  continue_model(s, *model, {.frames = 10, .variations = 2});
  add_human(s, *model, salsa_phrase("03.bvh", 0, 200));
  const std::string before = manifest_text();
  // A folder where B2's first clip must go: the step fails while writing its parts.
  fs::create_directories(dir() / "parts/B2-var1.npy");
  EXPECT_THROW(continue_model(s, *model, {.frames = 10, .variations = 2}), InputError);
  EXPECT_EQ(manifest_text(), before);
  EXPECT_EQ(s.parts.size(), 3u);
  EXPECT_EQ(load_session(dir()).parts.size(), 3u);
  fs::remove(dir() / "parts/B2-var1.npy");
  continue_model(s, *model, {.frames = 10, .variations = 2});
  EXPECT_EQ(load_session(dir()).parts.size(), 4u);
}

// ---------------------------------------------------------------- the CLI

struct SessionCliTest : SessionTest {
  std::string new_session(const fs::path& d, const std::string& mode) const {
    return "session new " + d.string() + " --model " + run.string() + " --mode " + mode +
           phrase_flags("02.bvh", "100-400");
  }
};

TEST_F(SessionCliTest, AlternatingSessionEndToEnd) {
  const std::string d = dir().string();
  auto r = run_chor(new_session(dir(), "alternating"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(contains(r.output, "next: B1, the model's")) << r.output;
  r = run_chor("session continue " + d + " --frames 30 --variations 2 --seed 3");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(contains(r.output, "B1: 2 variation(s) x 30 frames")) << r.output;
  EXPECT_TRUE(chor_ok("session choose " + d + " B1 2"));
  EXPECT_TRUE(chor_ok("session add " + d + phrase_flags("03.bvh", "0-200")));
  EXPECT_TRUE(chor_ok("session continue " + d +
                      " --frames 20 --temperature 0.5 --component-temperature 0.9 --sigma-schedule 0:1,0.5:0.8"));
  r = run_chor("session list " + d);
  EXPECT_TRUE(contains(r.output, "variation 2 of 2, seed 3, primed by A1")) << r.output;
  EXPECT_TRUE(contains(r.output, "primed by A1 B1 A2")) << r.output;
  EXPECT_TRUE(contains(r.output, "next: A3, the artist's")) << r.output;
  r = run_chor("session list " + d + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const json listed = json::parse(r.output);
  EXPECT_EQ(listed, manifest());
  EXPECT_EQ(listed["parts"][3]["provenance"]["sampling"]["temperature"], 0.5);
  EXPECT_EQ(listed["parts"][3]["provenance"]["sampling"]["component_temperature"], 0.9);
  EXPECT_EQ(listed["parts"][3]["provenance"]["sampling"]["sigma_schedule"], json::parse("[[0, 1], [0.5, 0.8]]"));

  // The CLI's B1 is the library's continuation with the same settings: the
  // verbs' defaults (rigid, planted feet, correlated noise), not the library's plain ones.
  const Session s = load_session(dir());
  EXPECT_EQ(s.parts[3].generation->settings.sampling.sigma_schedule, (std::vector<nn::SigmaKey>{{0, 1}, {0.5, 0.8}}))
      << "the schedule reads back as recorded";
  EXPECT_EQ(s.parts[1].chosen_clip.positions,
            continuations(*model, s.parts[0].chosen_clip,
                          {.frames = 30, .variations = 2, .seed = 3,
                           .sampling = verb_sampling(), .rigid = kDefaultRigid, .plant_feet = kDefaultPlantFeet})[1]
                .positions);

  const fs::path out = scratch.path / "out";
  r = run_chor("session export " + d + " -o " + out.string() + " --format bvh,csv,npy");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(load_clip(out / "piece.json").frames(), 300u);
  EXPECT_EQ(read_bvh(out / "piece.bvh").frames(), 300u);
  EXPECT_EQ(read_kinect_csv(out / "piece.csv").frames(), 300u);
  const json exported = json::parse(read_file(out / "export.json"));
  EXPECT_EQ(exported["format"], "chor.session-export");
  EXPECT_EQ(exported["outputs"][0]["name"], "piece");
  EXPECT_EQ(exported["outputs"][0]["parts"][1], json({{"id", "B1"}, {"frames", {150, 180}}}));
  r = run_chor("session replay " + d);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(contains(r.output, "reproduces (4 parts)")) << r.output;
}

TEST_F(SessionCliTest, ReinterpretationExportsTheArtistsAndTheModelsParts) {
  const std::string d = dir().string();
  EXPECT_TRUE(chor_ok(new_session(dir(), "reinterpretation")));
  EXPECT_TRUE(chor_ok("session continue " + d + " --frames 25"));
  EXPECT_TRUE(chor_ok("session add " + d + phrase_flags("03.bvh", "0-200")));
  EXPECT_TRUE(chor_ok("session continue " + d + " --frames 25 --most-likely"));
  const fs::path out = scratch.path / "out";
  EXPECT_TRUE(chor_ok("session export " + d + " -o " + out.string() + " --format npy"));
  EXPECT_EQ(load_clip(out / "human.json").frames(), 250u);
  EXPECT_EQ(load_clip(out / "model.json").frames(), 50u);
  const json exported = json::parse(read_file(out / "export.json"));
  EXPECT_EQ(exported["mode"], "reinterpretation");
  EXPECT_EQ(exported["outputs"][1]["parts"][1], json({{"id", "B2"}, {"frames", {25, 50}}}));
  EXPECT_TRUE(chor_ok("session replay " + d));

  // B2 replaced by B1's frames: the replay says which part no longer reproduces.
  fs::copy_file(dir() / "parts/B1-var1.npy", dir() / "parts/B2-var1.npy", fs::copy_options::overwrite_existing);
  const auto r = run_chor("session replay " + d);
  EXPECT_EQ(r.exit_code, 5) << r.output;
  EXPECT_TRUE(contains(r.output, "does not reproduce: B2")) << r.output;
  EXPECT_TRUE(contains(r.output, "B2-var1.json differs from frame 0")) << r.output;
}

TEST_F(SessionCliTest, RefusesBadInputWithClearErrorsAndKeepsTheSession) {
  Session s = start(SessionMode::Alternating);
  continue_model(s, *model, {.frames = 10, .variations = 2});
  const std::string before = manifest_text();
  const std::string d = dir().string(), other = (scratch.path / "other").string();
  const fs::path stick = scratch.file("stick.bvh", kStickBvh);
  const fs::path a1_only = scratch.path / "a1-only";
  create_session(a1_only, *model, SessionMode::Alternating, salsa_phrase("02.bvh", 0, 100));
  const std::string a1_only_manifest = read_file(a1_only / "session.json");
  const std::string start_other = "session new " + other + " --model " + run.string() + " --mode alternating";
  struct Case {
    std::string args;
    int exit_code;
    std::string message;
  };
  const std::vector<Case> cases = {
      {"session new " + other + " --model /no/such/run --mode alternating" + phrase_flags("02.bvh", "0-100"), 1,
       "/no/such/run"},
      {"session new " + other + " --model " + run.string() + " --mode duet" + phrase_flags("02.bvh", "0-100"), 2,
       "--mode duet: --model " + run.string() + " is a solo model"},
      {start_other + phrase_flags("02.bvh", "0-1"), 1, "needs at least 2"},
      {start_other + phrase_flags("02.bvh", "100-99999"), 2, "not within the file's 2102 frames"},
      {start_other + phrase_flags("02.bvh", "300-200"), 2, "--phrase"},
      {start_other + " --phrase " + stick.string(), 1, "kinect25 skeleton"},
      {start_other, 2, "--phrase"},
      {new_session(dir(), "alternating"), 2, "already holds a session"},
      {"session continue " + d + " --frames 10", 2, "the artist's A2 comes next"},
      {"session continue " + other + " --frames 10", 1, "no session here"},
      {"session choose " + d + " B1 9", 2, "B1 has 2 variation(s)"},
      {"session choose " + d + " B1 two", 2, "not a variation number"},
      {"session choose " + d + " A1 1", 2, "the artist's phrase"},
      {"session add " + d + phrase_flags("03.bvh", "0-1"), 1, "needs at least 2"},
      {"session add " + a1_only.string() + phrase_flags("03.bvh", "0-200"), 2, "the model's B1 comes next"},
      {"session export " + d, 2, "-o/--output"},
      {"session export " + d + " -o " + other + " --format fbx", 2, "'fbx' is not bvh, csv or npy"},
  };
  for (const Case& c : cases) {
    const auto r = run_chor(c.args);
    EXPECT_EQ(r.exit_code, c.exit_code) << c.args << "\n" << r.output;
    EXPECT_TRUE(contains(r.output, c.message)) << c.args << "\n" << r.output;
    EXPECT_FALSE(contains(r.output, "terminate")) << r.output;
  }
  EXPECT_EQ(manifest_text(), before);
  EXPECT_EQ(read_file(a1_only / "session.json"), a1_only_manifest);
  EXPECT_FALSE(fs::exists(fs::path(other) / "session.json"));

  json j = manifest();
  j["mode"] = "canon";
  write_file_atomic(dir() / "session.json", j.dump());
  auto r = run_chor("session list " + d);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_TRUE(contains(r.output, (dir() / "session.json").string() + ": mode: 'canon'")) << r.output;
  write_file_atomic(dir() / "session.json", "[1, 2");
  r = run_chor("session continue " + d + " --frames 10");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_TRUE(contains(r.output, "session.json: not valid JSON")) << r.output;
}

}  // namespace
}  // namespace chor::generate
