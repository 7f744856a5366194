// A duet as a user makes one (issue 16): couples imported, a partner model
// trained, a partner danced for a recorded leader (files and a stream), the
// couple rendered, and the errors that keep solo and partner models apart.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "eval/couple.hpp"
#include "motion/clip_store.hpp"
#include "motion/couple_clip.hpp"
#include "motion/import.hpp"
#include "render/scene.hpp"
#include "shared_fixture.hpp"
#include "test_util.hpp"

namespace chor {
namespace {

namespace fs = std::filesystem;
using test::run_chor;

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

bool same_colour(const render::Color& a, const render::Color& b) { return a.r == b.r && a.g == b.g && a.b == b.b; }

std::string salsa(const std::string& file) { return test::shared_data("cmu-dance/salsa/" + file).string(); }

// One small partner run for every test here, trained once a build: 200 steps on the salsa couples.
const fs::path& partner_run() {
  static const fs::path run = test::shared_fixture("cli-duet-partner", [](const fs::path& dir) {
    const fs::path corpus = dir / "couples", out = dir / "partner";
    const auto i = run_chor("import --couples " + test::shared_data("cmu-dance/salsa").string() +
                            " --fps-in 60 -q -o " + corpus.string());
    EXPECT_EQ(i.exit_code, 0) << i.output;
    const auto t = run_chor("train " + corpus.string() + " -o " + out.string() +
                            " --partner --augment swap --hidden 32 --layers 2 --steps 200 --val-every 100 -q");
    EXPECT_EQ(t.exit_code, 0) << t.output;
    return i.exit_code == 0 && t.exit_code == 0;
  }) / "partner";
  return run;
}

TEST(CliDuet, APartnerIsDancedForTheWholeLeaderInItsWorldFrame) {
  test::TempDir tmp;
  const auto r = run_chor("generate --model " + partner_run().string() + " --partner-of " + salsa("03.bvh") +
                          ":0-900 --fps-in 60 --variations 2 --format bvh,csv,npy -o " + tmp.path.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(contains(r.output, "wrote 2 partner(s) x 450 frames")) << r.output;
  const nlohmann::json manifest = nlohmann::json::parse(std::ifstream(tmp.path / "generate.json"));
  EXPECT_EQ(manifest.at("kind"), "partner");
  EXPECT_EQ(manifest.at("leader").at("frames"), 450);
  ImportOptions o;
  o.fps_in = {parse_fps_override("60")};
  const Clip leader = slice_frames(import_clip(salsa("03.bvh"), o), 0, 450);
  for (const char* name : {"03-partner1", "03-partner2"}) {
    const Clip partner = load_clip(tmp.path / (std::string(name) + ".json"));
    ASSERT_EQ(partner.frames(), leader.frames()) << name;
    EXPECT_TRUE(fs::exists(tmp.path / (std::string(name) + ".bvh")));
    EXPECT_TRUE(fs::exists(tmp.path / (std::string(name) + ".csv")));
    // In the leader's world: it starts a metre in front of it.
    const eval::CoupleStats s = eval::couple_stats(leader, partner, name);
    EXPECT_LT(s.root_distance_p5, 3.0) << name;
  }
}

// The reach a partner is drawn back within: the model's (its training couples'), --reach's, or refused.
TEST(CliDuet, APartnersReachIsItsModelsUnlessGiven) {
  test::TempDir tmp;
  const nlohmann::json config = nlohmann::json::parse(std::ifstream(partner_run() / "config.json"));
  const double own = config.at("partner_reach_m").get<double>();
  EXPECT_GT(own, 0.3);
  const std::string generate =
      "generate --model " + partner_run().string() + " --partner-of " + salsa("03.bvh") + ":0-120 --fps-in 60 -o ";
  for (const auto& [flag, reach] : {std::pair<std::string, double>{"", own}, {" --reach 2.5", 2.5}, {" --reach 0", 0}}) {
    const fs::path out = tmp.path / fmt::format("r{}", reach);
    const auto r = run_chor(generate + out.string() + flag);
    ASSERT_EQ(r.exit_code, 0) << r.output;
    EXPECT_DOUBLE_EQ(nlohmann::json::parse(std::ifstream(out / "generate.json")).at("reach_m").get<double>(), reach);
  }
  const auto bad = run_chor(generate + (tmp.path / "bad").string() + " --reach -1");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_TRUE(contains(bad.output, "--reach: -1 m is not between 0 and 100")) << bad.output;
}

// A partner's pulls move its root in world axes, which a rotation frame does not hold: no rotations partner is
// trained, and a config.json that says it is one is refused (it failed once the reach pull fired).
TEST(CliDuet, NoPartnerModelHasRotationFrames) {
  test::TempDir tmp;
  const fs::path corpus = tmp.path / "couples";
  const auto i = run_chor("import --couples " + salsa("02.bvh") + " " + salsa("17.bvh") +
                          " --fps-in 60 --val-fraction 0 -q -o " + corpus.string());
  ASSERT_EQ(i.exit_code, 0) << i.output;
  const auto t = run_chor("train " + corpus.string() + " -o " + (tmp.path / "rotations").string() +
                          " --partner --coords rotations --steps 1 -q");
  EXPECT_EQ(t.exit_code, 2) << t.output;
  EXPECT_TRUE(contains(t.output, "--coords rotations: a partner model's root")) << t.output;
  const fs::path run = tmp.path / "edited";
  fs::copy(partner_run(), run, fs::copy_options::recursive);
  nlohmann::json config = nlohmann::json::parse(std::ifstream(run / "config.json"));
  config["train"]["coordinates"] = "rotations";
  std::ofstream(run / "config.json") << config.dump();
  const auto g = run_chor("generate --model " + run.string() + " --partner-of " + salsa("03.bvh") + ":0-120 --fps-in 60 -o " +
                          (tmp.path / "out").string());
  EXPECT_EQ(g.exit_code, 1) << g.output;
  EXPECT_TRUE(contains(g.output, "config.json: train.coordinates: --coords rotations")) << g.output;
}

// A model of both bodies: trained on the couples without --partner, it continues a couple given as two recordings.
TEST(CliDuet, AModelOfBothDancersContinuesACouple) {
  test::TempDir tmp;
  const fs::path corpus = partner_run().parent_path() / "couples", run = tmp.path / "joint", out = tmp.path / "out";
  const auto t = run_chor("train " + corpus.string() + " -o " + run.string() + " --hidden 16 --layers 1 --steps 20 "
                          "--val-every 20 -q");
  ASSERT_EQ(t.exit_code, 0) << t.output;
  const std::string generate = "generate --model " + run.string() + " --prime " + salsa("03.bvh") +
                               ":0-120 --fps-in 60 --frames 45 --variations 2 -o ";
  const auto r = run_chor(generate + out.string() + " --prime-partner " + salsa("18.bvh"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(contains(r.output, "wrote 2 variation(s) x 45 frames")) << r.output;
  const nlohmann::json manifest = nlohmann::json::parse(std::ifstream(out / "generate.json"));
  EXPECT_EQ(manifest.at("prime").at("frames"), 60);  // 2 s of the files' 60 fps at the model's 30
  EXPECT_EQ(manifest.at("prime").at("partner"), salsa("18.bvh"));
  const Clip couple = load_clip(out / "03+18-var1.json");  // npy: a BVH holds one body
  ASSERT_EQ(couple.frames(), 45u);
  ASSERT_TRUE(is_couple(couple.skeleton));
  for (float v : couple.positions) ASSERT_TRUE(std::isfinite(v));
  // Two dancers apart on the floor, as the couple stood.
  const eval::CoupleStats s = eval::couple_stats(dancer_of(couple, 0), dancer_of(couple, 1), "couple");
  EXPECT_GT(s.root_distance_median, 0.2);
  EXPECT_LT(s.root_distance_median, 4.0);
  // One recording alone, a BVH of both, and a couple for a model of one body are refused, each saying why.
  const auto alone = run_chor(generate + (tmp.path / "alone").string());
  EXPECT_EQ(alone.exit_code, 1);
  EXPECT_TRUE(contains(alone.output, "give the other dancer with --prime-partner FILE")) << alone.output;
  const auto bvh = run_chor(generate + (tmp.path / "bvh").string() + " --prime-partner " + salsa("18.bvh") +
                            " --format bvh");
  EXPECT_EQ(bvh.exit_code, 2);
  EXPECT_TRUE(contains(bvh.output, "--format bvh: a BVH file holds one dancer's body")) << bvh.output;
  const auto solo = run_chor("generate --model " + std::string(CHOR_SOURCE_DIR) + "/models/cmu-dance --prime " +
                             salsa("03.bvh") + ":0-120 --fps-in 60 --prime-partner " + salsa("18.bvh") + " -o " +
                             (tmp.path / "solo").string());
  EXPECT_EQ(solo.exit_code, 2);
  EXPECT_TRUE(contains(solo.output, "is a model of one dancer")) << solo.output;
}

TEST(CliDuet, APartnerStreamsFromTheLeadersFirstFrameToItsLast) {
  const auto r = run_chor("generate --model " + partner_run().string() + " --partner-of " + salsa("03.bvh") +
                          ":0-200 --fps-in 60 --stream --rate 0 --frames 0 -q");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::istringstream lines(r.output);
  std::string line;
  int frames = 0;
  long last = -1;
  std::getline(lines, line);
  EXPECT_EQ(nlohmann::json::parse(line).at("format"), "chor.stream");
  while (std::getline(lines, line)) {
    const nlohmann::json j = nlohmann::json::parse(line);
    EXPECT_EQ(j.at("frame").get<long>(), last + 1);
    last = j.at("frame");
    ++frames;
  }
  EXPECT_EQ(frames, 100);  // 200 frames at 60 fps: the leader's 100 at 30
}

TEST(CliDuet, SoloAndPartnerModelsRefuseEachOthersInput) {
  test::TempDir tmp;
  const std::string out = " -o " + tmp.path.string();
  const auto prime = run_chor("generate --model " + partner_run().string() + " --prime " + salsa("03.bvh") +
                              " --fps-in 60" + out);
  EXPECT_EQ(prime.exit_code, 2);
  EXPECT_TRUE(contains(prime.output, "is a partner model")) << prime.output;
  const auto solo = run_chor("generate --model " + std::string(CHOR_SOURCE_DIR) + "/models/cmu-dance --partner-of " +
                             salsa("03.bvh") + " --fps-in 60" + out);
  EXPECT_EQ(solo.exit_code, 2);
  EXPECT_TRUE(contains(solo.output, "is a solo model")) << solo.output;
  const auto eval = run_chor("eval --model " + partner_run().string() + " --corpus " +
                             (partner_run().parent_path() / "couples").string());
  EXPECT_EQ(eval.exit_code, 2);
  EXPECT_TRUE(contains(eval.output, "measure it on a couple corpus with --duet")) << eval.output;
  const auto neither = run_chor("generate --model " + partner_run().string() + out);
  EXPECT_EQ(neither.exit_code, 2);
  EXPECT_TRUE(contains(neither.output, "--prime FILE")) << neither.output;
  const fs::path unmappable = tmp.file("robot.bvh",
                                       "HIERARCHY\nROOT base\n{\n  OFFSET 0 0 0\n  CHANNELS 3 Xposition Yposition "
                                       "Zposition\n  End Site\n  {\n    OFFSET 0 1 0\n  }\n}\nMOTION\nFrames: 2\n"
                                       "Frame Time: 0.0333333\n0 0 0\n0 0 0\n");
  const auto bad = run_chor("generate --model " + partner_run().string() + " --partner-of " + unmappable.string() + out);
  const auto import = run_chor("import " + unmappable.string() + " -o " + (tmp.path / "c").string());
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_EQ(import.exit_code, 1);
  EXPECT_TRUE(contains(bad.output, "robot.bvh")) << bad.output;
}

// --follower-root leader is a root-relative partner's; a partner that starts
// from a run whose root means otherwise is refused (exit 2, naming the option).
TEST(CliDuet, AFollowerPlacedFromItsLeaderIsARootRelativePartnersSetting) {
  test::TempDir tmp;
  const std::string couples = (partner_run().parent_path() / "couples").string();
  const std::string train = "train " + couples + " --steps 1 -q --follower-root leader -o ";
  const auto solo = run_chor(train + (tmp.path / "solo").string());
  EXPECT_EQ(solo.exit_code, 2);
  EXPECT_TRUE(contains(solo.output, "--follower-root: is a partner model's setting")) << solo.output;
  for (const std::string flag : {"--follower-velocity leader", "--leader b", "--leader-input zeroed"}) {
    const auto alone = run_chor("train " + couples + " --steps 1 -q " + flag + " -o " + (tmp.path / "alone").string());
    EXPECT_EQ(alone.exit_code, 2) << flag;
    EXPECT_TRUE(contains(alone.output, "is a partner model's setting (--partner)")) << flag << ": " << alone.output;
  }
  const auto world = run_chor(train + (tmp.path / "world").string() + " --partner --coords world");
  EXPECT_EQ(world.exit_code, 2);
  EXPECT_TRUE(contains(world.output, "--coords root-relative")) << world.output;
  const auto init = run_chor(train + (tmp.path / "init").string() + " --partner --hidden 32 --layers 2 --init " +
                             partner_run().string());
  EXPECT_EQ(init.exit_code, 2);
  EXPECT_TRUE(contains(init.output, "--follower-root")) << init.output;
  const auto placed = run_chor(train + (tmp.path / "placed").string() + " --partner --hidden 16 --layers 1");
  ASSERT_EQ(placed.exit_code, 0) << placed.output;
  const auto config = nlohmann::json::parse(std::ifstream(tmp.path / "placed/config.json"));
  EXPECT_EQ(config["train"]["partner"]["follower_root"], "leader");
  EXPECT_EQ(config["train"]["model"]["input"], 77);  // the follower's 75 values and its floor offset
}

TEST(CliDuet, EvalDuetPrintsTheCouplesFiguresAndWritesThem) {
  test::TempDir tmp;
  const fs::path report = tmp.path / "duet.json";
  const auto r = run_chor("eval --duet --model " + partner_run().string() + " --corpus " +
                          (partner_run().parent_path() / "couples").string() + " --seconds 8 --variations 1 -o " +
                          report.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(contains(r.output, "root distance median (m)")) << r.output;
  EXPECT_TRUE(contains(r.output, "baseline 2")) << r.output;
  const nlohmann::json j = nlohmann::json::parse(std::ifstream(report));
  EXPECT_EQ(j.at("takes").size(), 2u);  // the salsa couple corpus holds out two takes
  EXPECT_EQ(j.at("methods").size(), 3u);  // real, model, baseline 2 (no --baseline given)
  EXPECT_EQ(j.at("methods").at("model").at("couples"), 2);
}

// eval --duet dances its partners with every generation flag chor generate
// takes (one generate::Settings): --hold-bones on raw samples (--no-rigid)
// keeps the followers on their bones, and the report records the settings.
TEST(CliDuet, EvalDuetDancesThePartnersWithEveryGenerationFlag) {
  test::TempDir tmp;
  const std::string eval = "eval --duet --model " + partner_run().string() + " --corpus " +
                           (partner_run().parent_path() / "couples").string() +
                           " --seconds 8 --variations 1 --no-rigid --no-plant-feet -q -o ";
  const fs::path raw = tmp.path / "raw.json", held = tmp.path / "held.json";
  const auto r = run_chor(eval + raw.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto h = run_chor(eval + held.string() + " --hold-bones --temperature 0.9 --bf16");
  ASSERT_EQ(h.exit_code, 0) << h.output;
  const nlohmann::json a = nlohmann::json::parse(std::ifstream(raw)), b = nlohmann::json::parse(std::ifstream(held));
  EXPECT_FALSE(a.at("settings").at("hold_bones").get<bool>());
  EXPECT_TRUE(b.at("settings").at("hold_bones").get<bool>());
  EXPECT_TRUE(b.at("settings").at("bf16").get<bool>());
  EXPECT_EQ(b.at("settings").at("sampling").at("temperature"), 0.9);
  EXPECT_FALSE(b.at("settings").at("rigid").get<bool>());
  const double raw_stretch = a.at("methods").at("model").at("follower").at("stretch_m");
  const double held_stretch = b.at("methods").at("model").at("follower").at("stretch_m");
  EXPECT_LT(held_stretch, raw_stretch) << "the partners danced on their bones";
  EXPECT_EQ(a.at("methods").at("real").dump(), b.at("methods").at("real").dump());
}

// chor render LEADER PARTNER: two figures, two colours; a couple's clip is two figures as well.
TEST(CliDuet, TheCoupleRendersInTwoColours) {
  test::TempDir tmp;
  const auto g = run_chor("generate --model " + partner_run().string() + " --partner-of " + salsa("03.bvh") +
                          ":0-120 --fps-in 60 --format npy -o " + tmp.path.string());
  ASSERT_EQ(g.exit_code, 0) << g.output;
  ImportOptions o;
  o.fps_in = {parse_fps_override("60")};
  std::vector<std::string> notes;
  const render::Scene two =
      render::load_scene({{salsa("03.bvh"), {0, 120}}, {tmp.path / "03-partner1.json", {}}}, o, notes);
  ASSERT_EQ(two.figures.size(), 2u);
  EXPECT_FALSE(same_colour(two.figures[0].colours[0], two.figures[1].colours[0]));
  const fs::path couple = tmp.path / "couple.json";
  save_clip(join_dancers(slice_frames(import_clip(salsa("03.bvh"), o), 0, 60),
                         slice_frames(import_clip(salsa("18.bvh"), o), 0, 60), "couple"),
            tmp.path);
  const render::Scene one = render::load_scene({{couple, {}}}, o, notes);
  ASSERT_EQ(one.figures.size(), 2u);
  EXPECT_FALSE(same_colour(one.figures[0].colours[0], one.figures[1].colours[0]));
  EXPECT_EQ(one.figures[1].clip.joints(), 25u);
  const fs::path sheet = tmp.path / "couple.png";
  const auto r = run_chor("render " + salsa("03.bvh") + ":0-120 " + (tmp.path / "03-partner1.json").string() +
                          " --fps-in 60 --sheet 4 -o " + sheet.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(fs::exists(sheet));
}

}  // namespace
}  // namespace chor
