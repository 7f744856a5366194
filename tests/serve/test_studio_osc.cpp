// The studio's "osc" field: a generation job plays its first variation over
// OSC (liblo's oscdump receives it), paced at the model's rate, and can be
// cancelled while it plays; a bad target is a 400 naming the field.
#include <chrono>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "motion/clip_store.hpp"
#include "osc_dump.hpp"
#include "studio_fixture.hpp"

namespace chor::test {
namespace {

using nlohmann::json;
struct StudioOsc : StudioFixture {
  // Waits until job `id` has generated its `frames` and sent a first one over OSC; its status then.
  json wait_until_playing(long id, long frames) {
    const std::string path = "/api/jobs/" + std::to_string(id);
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    json status = studio->handle(get(path)).json();
    while (status["done"].get<long>() <= frames && std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
      status = studio->handle(get(path)).json();
    }
    return status;
  }
};

TEST_F(StudioOsc, AGenerationPlaysItsFirstVariationAtTheModelsRate) {
  OscDump dump;
  ASSERT_TRUE(dump.running());
  const int frames = 15;
  const auto start = std::chrono::steady_clock::now();
  const serve::Response r = studio->handle(post("/api/generate", json{{"prime", salsa_phrase("01.bvh", 0, 120)},
                                                                      {"frames", frames},
                                                                      {"variations", 2},
                                                                      {"osc", dump.target()}}));
  ASSERT_EQ(r.status, 202) << r.body;
  const json done = wait_job(r.json()["job"].get<long>());
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ASSERT_EQ(done["state"], "done") << done.dump().substr(0, 300);
  EXPECT_EQ(done["done"], done["total"]);
  const std::vector<OscMessage> received = dump.stop();
  const json& first = done["result"]["variations"][0];
  const double fps = first["fps"].get<double>();
  const std::vector<float> positions = first["positions"].get<std::vector<float>>();
  const std::size_t values = positions.size() / frames;
  std::vector<SentFrame> sent;
  for (long t = 0; t < frames; ++t)
    sent.push_back({t, t / fps, 1,
                    std::vector<float>(positions.begin() + t * values, positions.begin() + (t + 1) * values)});
  // The view rounds to 0.1 mm; OSC carries the floats themselves.
  expect_osc_frames(received, sent, first["skeleton"]["joints"].get<std::vector<std::string>>(), 6e-5);
  EXPECT_GE(seconds, (frames - 1) / fps) << "paced at the model's rate";
}

TEST_F(StudioOsc, CancellingStopsThePlayback) {
  OscDump dump;
  ASSERT_TRUE(dump.running());
  const serve::Response r = studio->handle(post(
      "/api/generate", json{{"prime", salsa_phrase("01.bvh", 0, 120)}, {"frames", 900}, {"osc", dump.target()}}));
  ASSERT_EQ(r.status, 202) << r.body;
  const long id = r.json()["job"].get<long>();
  EXPECT_EQ(wait_until_playing(id, 900)["state"], "running") << "generated; now playing 30 s";
  EXPECT_EQ(studio->handle({"DELETE", "/api/jobs/" + std::to_string(id), {}, ""}).status, 200);
  const json cancelled = wait_job(id);
  EXPECT_EQ(cancelled["state"], "cancelled");
  EXPECT_LT(cancelled["done"].get<long>(), 1800) << "stopped before the 30 s had played";
}

// A continue job saves the part, frees the session, then plays the chosen variation.
TEST_F(StudioOsc, AContinuePlaysTheChosenVariationWhileTheSessionIsFree) {
  serve::Response r = studio->handle(
      post("/api/sessions", json{{"name", "duet"}, {"mode", "alternating"}, {"phrase", salsa_phrase("01.bvh", 0, 90)}}));
  ASSERT_EQ(r.status, 201) << r.body.substr(0, 300);
  OscDump dump;
  ASSERT_TRUE(dump.running());
  const long frames = 30;
  r = studio->handle(post("/api/sessions/duet/continue", json{{"frames", frames}, {"variations", 2}, {"osc", dump.target()}}));
  ASSERT_EQ(r.status, 202) << r.body;
  const long id = r.json()["job"].get<long>();
  EXPECT_EQ(wait_until_playing(id, frames)["state"], "running") << "still playing its second of frames";
  r = studio->handle(post("/api/sessions/duet/choose", json{{"part", "B1"}, {"variation", 2}}));
  EXPECT_EQ(r.status, 200) << "the session is free while its part plays: " << r.body.substr(0, 300);
  ASSERT_EQ(wait_job(id)["state"], "done");
  const Clip chosen = load_clip(data.path / "sessions" / "duet" / "parts" / "B1-var1.json");
  std::vector<SentFrame> sent;
  for (long t = 0; t < frames; ++t)
    sent.push_back({t, t / chosen.fps, 1, std::vector<float>(chosen.frame(t), chosen.frame(t) + chosen.joints() * 3)});
  expect_osc_frames(dump.stop(), sent, chosen.skeleton.names, 1e-6);
}

TEST_F(StudioOsc, ABadTargetIsRefusedNamingTheField) {
  for (const std::string bad : {"127.0.0.1:0", "localhost", "no-such-host.invalid:9000"}) {
    const serve::Response r = studio->handle(
        post("/api/generate", json{{"prime", salsa_phrase("01.bvh", 0, 120)}, {"frames", 5}, {"osc", bad}}));
    EXPECT_EQ(r.status, 400) << bad << ": " << r.body;
    EXPECT_NE(r.json()["error"].get<std::string>().find("osc: '" + bad + "'"), std::string::npos) << r.body;
  }
  const serve::Response r = studio->handle(
      post("/api/generate", json{{"prime", salsa_phrase("01.bvh", 0, 120)}, {"frames", 5}, {"osc", 9000}}));
  EXPECT_EQ(r.status, 400) << r.body;
}

}  // namespace
}  // namespace chor::test
