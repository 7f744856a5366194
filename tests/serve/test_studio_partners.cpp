// The studio with a partner model (issue 16): the artist's phrase is the
// leader, a job dances K partners as long as it (as chor generate
// --partner-of does), each dancer exports as BVH, and solo and partner models
// refuse each other's requests with a 400 naming the field.
#include <array>
#include <cmath>
#include <filesystem>
#include <memory>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "generate/generate.hpp"
#include "generate/partner.hpp"
#include "motion/bvh.hpp"
#include "motion/clip_store.hpp"
#include "salsa_couples.hpp"
#include "studio_fixture.hpp"

namespace chor::test {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// A studio on a partner run (two salsa takes, briefly trained) beside the solo fixture's.
struct StudioPartners : StudioFixture {
  static inline std::unique_ptr<TempDir> partner_dir;
  static inline fs::path partner_run;
  std::unique_ptr<serve::Studio> duet;

  static void SetUpTestSuite() {
    StudioFixture::SetUpTestSuite();
    if (partner_dir) return;
    partner_dir = std::make_unique<TempDir>();
    const Corpus couples = salsa_couples({{"01", "16"}, {"02", "17"}}, 600, 0.5);
    save_corpus(couples, partner_dir->path / "couples", false);
    partner_run = partner_dir->path / "partner";
    const train::TrainConfig c = tiny_partner_config(tiny_model(), 20);
    train::train(couples, (partner_dir->path / "couples").string(), c, partner_run, false,
                 [](const train::StepReport&) {});
  }

  void SetUp() override {
    StudioFixture::SetUp();
    duet = std::make_unique<serve::Studio>(partner_config());
  }

  serve::StudioConfig partner_config() const {
    serve::StudioConfig c = config();
    c.model = partner_run;
    return c;
  }

  // A finished partner job for frames [0, 240) of take 03 at 60 fps (120 at the model's 30).
  json partner_job(const json& extra = json::object()) {
    json body = {{"leader", salsa_phrase("03.bvh", 0, 240)}, {"variations", 2}, {"seed", 5}};
    body.update(extra);
    const serve::Response r = duet->handle(post("/api/generate", body));
    EXPECT_EQ(r.status, 202) << r.body;
    return wait_job(*duet, r.json().value("job", 0L));
  }
};

// Frame t's root over the floor (x, z) of a clip_view on the Kinect skeleton (SpineBase is joint 0).
std::array<double, 2> floor_root(const json& view, std::size_t t) {
  const std::size_t at = t * 25 * 3;
  return {view["positions"][at].get<double>(), view["positions"][at + 2].get<double>()};
}

TEST_F(StudioPartners, StatusNamesTheModelsKind) {
  EXPECT_EQ(duet->handle(get("/api/status")).json()["model"]["kind"], "partner");
  EXPECT_EQ(studio->handle(get("/api/status")).json()["model"]["kind"], "solo");
}

TEST_F(StudioPartners, AJobDancesKPartnersAsLongAsTheLeaderFacingIt) {
  const json done = partner_job();
  ASSERT_EQ(done["state"], "done") << done.dump().substr(0, 300);
  const json& result = done["result"];
  EXPECT_EQ(result["kind"], "partner");
  EXPECT_EQ(result["leader"]["frames"], 120);  // 240 frames at 60 fps -> the model's 30
  EXPECT_EQ(result["start_frames"], 30);       // the leader's first second, turned to face it
  EXPECT_EQ(done["done"], 90);                 // progress: the frames danced after the start
  ASSERT_EQ(result["partners"].size(), 2u);
  for (const json& p : result["partners"]) {
    EXPECT_EQ(p["frames"], 120);
    EXPECT_EQ(p["positions"].size(), 120u * 25 * 3);
    // facing_start: a metre away from the leader on the floor in the first frame.
    const auto a = floor_root(result["leader"], 0), b = floor_root(p, 0);
    EXPECT_NEAR(std::hypot(a[0] - b[0], a[1] - b[1]), generate::kPartnerStartDistance, 1e-3);
  }
  EXPECT_EQ(result["partners"][0]["name"], "03-partner1");
  EXPECT_NE(result["partners"][0]["sampler_seed"], result["partners"][1]["sampler_seed"]);
  EXPECT_NE(result["partners"][0]["positions"], result["partners"][1]["positions"]);  // two draws, two dances
}

TEST_F(StudioPartners, AStartPhraseIsThePartnersFirstFrames) {
  const json done = partner_job({{"start", salsa_phrase("18.bvh", 0, 60)}});
  ASSERT_EQ(done["state"], "done") << done.dump().substr(0, 300);
  EXPECT_EQ(done["result"]["start_frames"], 30);
  const model::Model model = model::load_run(partner_run, "best");
  const Clip start = generate::read_prime(model, shared_data("cmu-dance/salsa/18.bvh"), {0, 60},
                                          generate::import_options({{}, {}, {"60"}, "cm", {}}));
  const json& partner = done["result"]["partners"][1];
  for (std::size_t i = 0; i < start.positions.size(); i += 101)
    EXPECT_NEAR(partner["positions"][i].get<double>(), start.positions[i], 1e-4) << i;
}

TEST_F(StudioPartners, EachDancerExportsAsBvhOfTheLeadersLength) {
  const json done = partner_job();
  ASSERT_EQ(done["state"], "done") << done.dump().substr(0, 300);
  const std::string id = std::to_string(done["id"].get<long>());
  for (const char* dancer : {"leader", "partner2"}) {
    const serve::Response r = duet->handle(get("/api/export", {{"job", id}, {"dancer", dancer}}));
    ASSERT_EQ(r.status, 200) << dancer << ": " << r.body.substr(0, 200);
    const Clip clip = bvh_to_clip(parse_bvh(r.body, dancer), {}, dancer);  // cm, the leader's unit
    EXPECT_EQ(clip.frames(), 120u) << dancer;
  }
  EXPECT_EQ(duet->handle(get("/api/export", {{"job", id}, {"dancer", "partner2"}})).download, "03-partner2.bvh");
  expect_error(duet->handle(get("/api/export", {{"job", id}, {"dancer", "partner3"}})), 400, "dancer");
  expect_error(duet->handle(get("/api/export", {{"job", id}, {"dancer", "follower"}})), 400, "dancer");
  expect_error(duet->handle(get("/api/export", {{"job", id}, {"session", "x"}})), 400, "not both");
  expect_error(duet->handle(get("/api/export", {{"job", "999"}})), 404, "job 999");
}

TEST_F(StudioPartners, SoloAndPartnerModelsRefuseEachOthersRequestsNamingTheField) {
  const json phrase = salsa_phrase("03.bvh", 0, 240);
  expect_error(duet->handle(post("/api/generate", json{{"prime", phrase}})), 400, "prime: partner is a partner model");
  expect_error(duet->handle(post("/api/generate", json{{"frames", 10}})), 400, "leader: missing");
  expect_error(studio->handle(post("/api/generate", json{{"leader", phrase}})), 400,
               "leader: " + run.filename().string() + " is a solo model");
  expect_error(studio->handle(post("/api/generate", json{{"prime", phrase}, {"start", phrase}})), 400, "start:");
  // A solo job has no dancers to export.
  const serve::Response solo = studio->handle(post("/api/generate", json{{"prime", phrase}, {"frames", 3}}));
  ASSERT_EQ(solo.status, 202) << solo.body;
  const json done = wait_job(solo.json()["job"].get<long>());
  expect_error(studio->handle(get("/api/export", {{"job", std::to_string(done["id"].get<long>())}})), 400,
               "not a partner job");
  // A partner model's sessions are duets: the other modes are refused before any session is made.
  expect_error(duet->handle(post("/api/sessions", json{{"name", "p"}, {"mode", "alternating"}, {"phrase", phrase}})),
               400, "is a partner model");
  const serve::Response created =
      duet->handle(post("/api/sessions", json{{"name", "p"}, {"mode", "duet"}, {"phrase", phrase}}));
  ASSERT_EQ(created.status, 201) << created.body;
  const serve::Response continued = duet->handle(post("/api/sessions/p/continue", json{{"variations", 2}}));
  ASSERT_EQ(continued.status, 202) << continued.body;
  const json view = wait_job(*duet, continued.json()["job"].get<long>());
  ASSERT_EQ(view.at("result").at("parts").size(), 2u) << view.dump();
  EXPECT_EQ(view.at("result").at("parts")[1].at("frames"), view.at("result").at("parts")[0].at("frames"));
  ASSERT_EQ(duet->handle(post("/api/sessions/p/add", json{{"phrase", phrase}})).status, 200);
  // A solo model does not continue the duet.
  expect_error(studio->handle(post("/api/sessions/p/continue", json::object())), 400, "a duet session");
}

TEST_F(StudioPartners, BadLeadersAndStartsAreRefusedBeforeAnyJob) {
  auto refused = [&](const json& body, const std::string& words) {
    expect_error(duet->handle(post("/api/generate", body)), 400, words);
  };
  refused({{"leader", "03.bvh"}}, "leader: must be an object");
  refused({{"leader", salsa_phrase("03.bvh", 200, 100)}}, "leader: end 100 must be after begin 200");
  refused({{"leader", salsa_phrase("03.bvh", 0, 99999)}}, "99999");
  refused({{"leader", salsa_phrase("03.bvh", 0, 240)}, {"start", salsa_phrase("18.bvh", 0, 240)}},
          "start: its 120 frames are not shorter than the leader's 120");
  refused({{"leader", salsa_phrase("03.bvh", 0, 240)}, {"variations", 9}}, "variations");
  serve::StudioConfig c = partner_config();
  c.limits.max_frames = 100;
  serve::Studio short_jobs(c);
  expect_error(short_jobs.handle(post("/api/generate", json{{"leader", salsa_phrase("03.bvh", 0, 240)}})), 400,
               "leader: 120 frames at the model's 30 fps is more than a job dances (at most 100)");
  expect_error(duet->handle(get("/api/export", {{"job", "x"}})), 400, "job");
  EXPECT_TRUE(duet->jobs().list().empty());
}

}  // namespace
}  // namespace chor::test
