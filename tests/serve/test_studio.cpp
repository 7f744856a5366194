// The studio's handlers, without sockets: every path, number and body a client
// can send is checked; generation jobs and sessions do what the library does.
#include <chrono>
#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/atomic_file.hpp"
#include "generate/session.hpp"
#include "motion/bvh.hpp"
#include "motion/clip_store.hpp"
#include "serve/jobs.hpp"
#include "studio_fixture.hpp"

namespace chor::test {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

using StudioPaths = StudioFixture;
using StudioRequests = StudioFixture;
using StudioGenerate = StudioFixture;
using StudioSessions = StudioFixture;

TEST_F(StudioPaths, RefusesWhatLeadsOutsideTheDataFolders) {
  for (const std::string bad : {"../etc/passwd", "/etc/passwd", "cmu-dance/../cmu-dance/salsa/01.bvh",
                                "cmu-dance/./salsa/01.bvh", "cmu-dance//salsa/01.bvh", "cmu-dance\\salsa", ""})
    expect_error(studio->handle(get("/api/clip", {{"path", bad}})), 400, "path");
  expect_error(studio->handle(get("/api/clip", {{"path", "elsewhere/01.bvh"}})), 404, "not in a data folder");
  expect_error(studio->handle(get("/api/clip", {{"path", "cmu-dance/salsa/99.bvh"}})), 404, "does not exist");
  // A symlink inside the folder that leads out of it.
  fs::create_symlink("/etc", data.path / "escape");
  expect_error(studio->handle(get("/api/clip", {{"path", label() + "/escape/hostname"}})), 400, "leads outside");
  EXPECT_THROW(studio->resolve(label() + "/escape"), serve::HttpError);
  EXPECT_EQ(studio->resolve("cmu-dance/salsa/01.bvh"), fs::canonical(shared_data("cmu-dance/salsa/01.bvh")));
}

TEST_F(StudioPaths, ListsRecordingsAndOpensAClip) {
  const json files = studio->handle(get("/api/files")).json();
  bool found = false;
  for (const json& f : files["files"]) found |= f["path"] == "cmu-dance/salsa/01.bvh" && f["kind"] == "bvh";
  EXPECT_TRUE(found) << files.dump().substr(0, 400);
  const serve::Response r = studio->handle(get("/api/clip", {{"path", "cmu-dance/salsa/01.bvh"}, {"fps", "60"}}));
  ASSERT_EQ(r.status, 200) << r.body.substr(0, 300);
  const json c = r.json();
  EXPECT_EQ(c["fps"], 60);
  const std::size_t joints = c["skeleton"]["joints"].size();
  EXPECT_EQ(c["positions"].size(), c["frames"].get<std::size_t>() * joints * 3);
  expect_error(studio->handle(get("/api/clip", {{"path", "cmu-dance/salsa/01.bvh"}, {"fps", "-3"}})), 400, "fps");
  expect_error(studio->handle(get("/api/clip", {{"path", "cmu-dance/salsa/01.bvh"}, {"fps", "6x"}})), 400, "fps");
}

// A BVH's length unit is the request's (units=), else the library's default
// (centimetres, as CMU's files); what comes back is always metres.
TEST_F(StudioPaths, ReadsABvhInTheUnitsAskedAndAnswersInMetres) {
  auto positions = [&](const std::string& units) {
    std::map<std::string, std::string> query = {{"path", "cmu-dance/salsa/01.bvh"}, {"fps", "60"}};
    if (!units.empty()) query["units"] = units;
    const serve::Response r = studio->handle(get("/api/clip", query));
    EXPECT_EQ(r.status, 200) << r.body.substr(0, 300);
    EXPECT_EQ(r.json()["units"], "m");
    return r.json()["positions"];
  };
  const json cm = positions(""), m = positions("m"), mm = positions("mm");
  ASSERT_EQ(cm, positions("cm"));
  ASSERT_EQ(m.size(), cm.size());
  ASSERT_EQ(mm.size(), cm.size());
  for (std::size_t i = 0; i < cm.size(); i += 97) {
    ASSERT_NEAR(m[i].get<double>(), 100 * cm[i].get<double>(), 0.01) << i;
    ASSERT_NEAR(mm[i].get<double>(), cm[i].get<double>() / 10, 1e-4) << i;
  }
  for (const std::string bad : {"furlong", "CM", ""})
    expect_error(studio->handle(get("/api/clip", {{"path", "cmu-dance/salsa/01.bvh"}, {"units", bad}})), 400,
                 "units: '" + bad + "' is not a length unit");
  json prime = salsa_phrase("01.bvh", 0, 120);
  prime["units"] = "parsec";
  expect_error(studio->handle(post("/api/generate", json{{"prime", prime}})), 400, "units");
  prime["units"] = 5;
  expect_error(studio->handle(post("/api/generate", json{{"prime", prime}})), 400, "units: 5 is not a string");
  expect_error(studio->handle(post("/api/sessions", json{{"name", "s"}, {"mode", "alternating"}, {"phrase", prime}})),
               400, "units");
}

TEST_F(StudioPaths, ServesTheFrontEndAndNothingElse) {
  serve::Response r = studio->handle(get("/"));
  EXPECT_EQ(r.status, 200);
  EXPECT_NE(r.body.find("chor studio"), std::string::npos);
  EXPECT_EQ(r.content_type.rfind("text/html", 0), 0u);
  r = studio->handle(get("/three/build/three.module.js"));
  EXPECT_EQ(r.status, 200);
  EXPECT_EQ(r.content_type.rfind("text/javascript", 0), 0u);
  EXPECT_EQ(studio->handle(get("/three/package.json")).status, 404);
  EXPECT_EQ(studio->handle(get("/node_modules/three/package.json")).status, 404);
  EXPECT_EQ(studio->handle(get("/../index.html")).status, 400);
  EXPECT_EQ(studio->handle(get("/missing.js")).status, 404);
  EXPECT_EQ(studio->handle(post("/index.html", std::string())).status, 405);
}

TEST_F(StudioRequests, AnswersBadBodiesAndNumbersWithAMessage) {
  expect_error(studio->handle(post("/api/generate", std::string("{\"frames\": 10,"))), 400, "not valid JSON");
  expect_error(studio->handle(post("/api/generate", std::string("[1, 2]"))), 400, "JSON object");
  expect_error(studio->handle(post("/api/generate", std::string(100 * 1024, ' '))), 413, "bytes");
  const json prime = salsa_phrase("01.bvh", 0, 120);
  expect_error(studio->handle(post("/api/generate", json{{"prime", prime}, {"frames", 0}})), 400, "frames");
  expect_error(studio->handle(post("/api/generate", json{{"prime", prime}, {"frames", 1000000}})), 400, "frames");
  expect_error(studio->handle(post("/api/generate", json{{"prime", prime}, {"frames", "ten"}})), 400, "frames");
  expect_error(studio->handle(post("/api/generate", json{{"prime", prime}, {"frames", 1.5}})), 400, "frames");
  expect_error(studio->handle(post("/api/generate", json{{"prime", prime}, {"variations", 99}})), 400, "variations");
  expect_error(studio->handle(post("/api/generate", json{{"prime", prime}, {"temperature", 0}})), 400, "temperature");
  expect_error(studio->handle(post("/api/generate", json{{"prime", prime}, {"seed", -1}})), 400, "seed");
  expect_error(studio->handle(post("/api/generate", json{{"prime", prime}, {"component_temperature", 0}})), 400,
               "component_temperature");
  expect_error(studio->handle(post("/api/generate", json{{"prime", prime}, {"sigma_schedule", 5}})), 400,
               "sigma_schedule");
  expect_error(studio->handle(post("/api/generate", json{{"prime", prime}, {"sigma_schedule", "0:1,x"}})), 400,
               "sigma_schedule: 'x' is not SECONDS:FACTOR");
  expect_error(studio->handle(post("/api/generate", json{{"prime", prime}, {"most_likely", 1}})), 400, "most_likely");
  expect_error(studio->handle(post("/api/generate", json{{"frames", 10}})), 400, "prime");
  expect_error(studio->handle(post("/api/generate", json{{"prime", salsa_phrase("01.bvh", 50, 20)}})), 400, "end");
  expect_error(studio->handle(post("/api/generate", json{{"prime", salsa_phrase("01.bvh", 0, 99999)}})), 400,
               "not within");
  expect_error(studio->handle(post("/api/generate", json{{"prime", {{"path", "/etc/passwd"}}}})), 400, "absolute");
  expect_error(studio->handle(get("/api/jobs/abc")), 400, "id");
  expect_error(studio->handle(get("/api/jobs/12345")), 404, "no such job");
  expect_error(studio->handle(get("/api/nothing")), 404, "no such endpoint");
  expect_error(studio->handle(get("/api/sessions/..")), 400, "session name");
  expect_error(studio->handle(get("/api/sessions/none")), 404, "no such session");
  expect_error(studio->handle(post("/api/sessions", json{{"name", "a/b"}, {"mode", "alternating"}})), 400, "session name");
  expect_error(studio->handle(post("/api/sessions", json{{"name", "s"}, {"mode", "sideways"}})), 400, "mode");
}

// Bytes that are not UTF-8, or UTF-8 that is not JSON, in a body, a path or a
// query value: 400 with a message, never 500.
TEST_F(StudioRequests, AnswersBytesThatAreNotUtf8WithAMessage) {
  std::string ff, c3;
  for (int i = 0; i < 16; ++i) ff += "\xff\xfe";
  for (int i = 0; i < 16; ++i) c3 += "\xc3\xbf\xc3\xbe";
  for (const std::string& body : std::vector<std::string>{ff, c3, "{\"name\": \"\xff\"}", "{\"\xc3\": 1, " + ff}) {
    for (const char* path : {"/api/generate", "/api/sessions"}) {
      const serve::Response r = studio->handle(post(path, body));
      EXPECT_EQ(r.status, 400) << path << ": " << r.body.substr(0, 200);
      ASSERT_NO_THROW((void)r.json()) << r.body.substr(0, 200);
      EXPECT_TRUE(r.json().contains("error"));
    }
  }
  expect_error(studio->handle(post("/api/sessions", json::parse("{\"name\": \"\\u00ff\", \"mode\": \"x\"}"))), 400,
               "session name");
  expect_error(studio->handle(get("/api/clip", {{"path", "cmu-dance/\xff\xfe.bvh"}})), 404, "");
  expect_error(studio->handle(get("/api/clip", {{"path", "cmu-dance/salsa/01.bvh"}, {"clip", "\xff"}})), 400, "clip");
  expect_error(studio->handle(get("/api/sessions/\xff\xfe")), 400, "session name");
  expect_error(studio->handle(get("/api/\xc3")), 404, "no such endpoint");
  expect_error(studio->handle(get("")), 400, "must start with /");  // found by fuzz_studio: was a 500
  expect_error(studio->handle(get("api/status")), 400, "must start with /");
}

TEST_F(StudioRequests, WithoutAModelViewsButDoesNotGenerate) {
  serve::Studio viewer(config(false));
  EXPECT_EQ(viewer.handle(get("/api/status")).json()["model"], nullptr);
  expect_error(viewer.handle(post("/api/generate", json{{"prime", salsa_phrase("01.bvh", 0, 120)}})), 409, "without a model");
}

TEST_F(StudioGenerate, AJobReturnsKVariationsOfTheAskedLength) {
  const serve::Response r = studio->handle(post(
      "/api/generate", json{{"prime", salsa_phrase("01.bvh", 0, 120)}, {"frames", 12}, {"variations", 3}, {"seed", 7}}));
  ASSERT_EQ(r.status, 202) << r.body;
  const json done = wait_job(r.json()["job"].get<long>());
  ASSERT_EQ(done["state"], "done") << done.dump().substr(0, 300);
  EXPECT_EQ(done["done"], 12);
  const json& result = done["result"];
  ASSERT_EQ(result["variations"].size(), 3u);
  for (const json& v : result["variations"]) {
    EXPECT_EQ(v["frames"], 12);
    EXPECT_EQ(v["positions"].size(), 12u * 25 * 3);
  }
  EXPECT_EQ(result["prime"]["frames"], 60);  // 120 frames at 60 fps -> the model's 30
}

// Polls until `holds` does, for at most a minute: as fast as the worker thread
// when it is fast, failing only when it is stuck (a loaded machine can delay it
// for seconds).
bool within_a_minute(const std::function<bool()>& holds) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (!holds()) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return true;
}

TEST(StudioJobs, QueueIsBoundedAndQueuedJobsCancel) {
  std::atomic<bool> release{false};
  serve::Jobs jobs(2, 8);
  auto blocking = [&](const serve::JobProgress& progress) {
    while (!release) {
      progress(0, 1);
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    return json{{"ok", true}};
  };
  const auto first = jobs.submit("block", blocking), second = jobs.submit("block", blocking);
  ASSERT_TRUE(first && second);
  EXPECT_FALSE(jobs.submit("block", blocking));  // full
  EXPECT_TRUE(jobs.cancel(*second));
  EXPECT_EQ((*jobs.status(*second))["state"], "cancelled");
  EXPECT_TRUE(jobs.cancel(*first));  // running: stops at its next progress report
  ASSERT_TRUE(within_a_minute([&] { return (*jobs.status(*first))["state"] != "running"; }))
      << "the cancelled job is still running";
  EXPECT_EQ((*jobs.status(*first))["state"], "cancelled");
  const auto failing = jobs.submit("fail", [](const serve::JobProgress&) -> json { throw std::runtime_error("no"); });
  ASSERT_TRUE(failing);
  ASSERT_TRUE(within_a_minute([&] { return (*jobs.status(*failing))["state"] == "failed"; }))
      << (*jobs.status(*failing)).dump();
  EXPECT_EQ((*jobs.status(*failing))["error"], "no");
}

// "Keep" on a free generation starts a session from the same phrase and
// generates B1 with the same settings: the session's candidates are the
// variations the page showed (to the 0.1 mm they were sent with).
TEST_F(StudioSessions, KeepingAShownVariationGivesTheSameFrames) {
  const json settings = {{"frames", 12}, {"variations", 2}, {"seed", 9}, {"temperature", 0.9}};
  json request = settings;
  request["prime"] = salsa_phrase("01.bvh", 0, 90);
  serve::Response r = studio->handle(post("/api/generate", request));
  ASSERT_EQ(r.status, 202) << r.body;
  const json shown = wait_job(r.json()["job"].get<long>());
  ASSERT_EQ(shown["state"], "done") << shown.dump().substr(0, 300);
  r = studio->handle(
      post("/api/sessions", json{{"name", "kept"}, {"mode", "alternating"}, {"phrase", salsa_phrase("01.bvh", 0, 90)}}));
  ASSERT_EQ(r.status, 201) << r.body.substr(0, 300);
  r = studio->handle(post("/api/sessions/kept/continue", settings));
  ASSERT_EQ(r.status, 202) << r.body;
  ASSERT_EQ(wait_job(r.json()["job"].get<long>())["state"], "done");
  const generate::Session s = generate::load_session(studio->sessions_folder() / "kept");
  ASSERT_EQ(s.parts.size(), 2u);
  for (int k = 0; k < 2; ++k) {
    const Clip b1 = load_clip(s.dir / s.parts[1].candidates[k].clip);
    const json& sent = shown["result"]["variations"][k]["positions"];
    ASSERT_EQ(sent.size(), b1.positions.size());
    for (std::size_t i = 0; i < b1.positions.size(); ++i)
      ASSERT_NEAR(sent[i].get<double>(), b1.positions[i], 0.5e-4 + 1e-6) << "variation " << k + 1 << " value " << i;
  }
}

// A session made through the API holds the parts the library makes from the same steps.
TEST_F(StudioSessions, CreatedContinuedChosenAndExportedAsThroughTheLibrary) {
  serve::Response r = studio->handle(
      post("/api/sessions", json{{"name", "duet"}, {"mode", "alternating"}, {"phrase", salsa_phrase("01.bvh", 0, 90)}}));
  ASSERT_EQ(r.status, 201) << r.body.substr(0, 300);
  EXPECT_EQ(r.json()["next"]["id"], "B1");
  expect_error(studio->handle(post("/api/sessions/duet/add", json{{"phrase", salsa_phrase("02.bvh", 0, 60)}})), 400,
               "comes next");
  const json settings = {{"frames", 10},        {"variations", 2},
                         {"seed", 3},           {"temperature", 0.8},
                         {"component_temperature", 0.9}, {"sigma_schedule", "0:1,0.2:0.5"}};
  r = studio->handle(post("/api/sessions/duet/continue", settings));
  ASSERT_EQ(r.status, 202) << r.body;
  const json done = wait_job(r.json()["job"].get<long>());
  ASSERT_EQ(done["state"], "done") << done.dump().substr(0, 300);
  EXPECT_EQ(done["result"]["candidates"]["variations"].size(), 2u);
  r = studio->handle(post("/api/sessions/duet/choose", json{{"part", "B1"}, {"variation", 2}}));
  ASSERT_EQ(r.status, 200) << r.body.substr(0, 300);
  expect_error(studio->handle(post("/api/sessions/duet/choose", json{{"part", "B1"}, {"variation", 3}})), 400, "3");
  r = studio->handle(post("/api/sessions/duet/add", json{{"phrase", salsa_phrase("02.bvh", 0, 60)}}));
  ASSERT_EQ(r.status, 200) << r.body.substr(0, 300);
  const json view = r.json();
  ASSERT_EQ(view["parts"].size(), 3u);
  EXPECT_EQ(view["parts"][1]["chosen"], 2);

  // The same steps through the library.
  TempDir lib;
  const model::Model model = model::load_run(run);
  auto phrase = [](const std::string& file, std::size_t end) {
    return generate::PhraseSource{fs::canonical(shared_data("cmu-dance/salsa/" + file)), {0, end}, {"60"}, "cm", {}};
  };
  generate::Session s = generate::create_session(lib.path / "duet", model, generate::SessionMode::Alternating,
                                                 phrase("01.bvh", 90));
  generate::Settings g;
  g.frames = 10;
  g.variations = 2;
  g.seed = 3;
  g.sampling = generate::verb_sampling();  // the studio samples as the verbs do by default
  g.sampling.temperature = 0.8;
  g.sampling.component_temperature = 0.9;
  g.sampling.sigma_schedule = {{0, 1}, {0.2, 0.5}};
  g.sampling.sigma_repeat = false;
  g.rigid = generate::kDefaultRigid;
  g.plant_feet = generate::kDefaultPlantFeet;
  generate::continue_model(s, model, g);
  generate::choose(s, "B1", 2);
  generate::add_human(s, model, phrase("02.bvh", 60));

  const generate::Session api = generate::load_session(studio->sessions_folder() / "duet");
  ASSERT_EQ(api.parts.size(), s.parts.size());
  for (std::size_t i = 0; i < s.parts.size(); ++i) {
    EXPECT_EQ(api.parts[i].id, s.parts[i].id);
    EXPECT_EQ(api.parts[i].frames, s.parts[i].frames);
    EXPECT_EQ(api.parts[i].chosen, s.parts[i].chosen);
    EXPECT_EQ(api.parts[i].chosen_clip.positions, s.parts[i].chosen_clip.positions) << api.parts[i].id;
  }
  r = studio->handle(get("/api/export", {{"session", "duet"}, {"format", "bvh"}}));
  ASSERT_EQ(r.status, 200) << r.body.substr(0, 300);
  EXPECT_EQ(r.download, "duet-piece.bvh");
  EXPECT_EQ(r.body, format_bvh(clip_to_bvh(generate::export_piece(s).front().clip)));
  EXPECT_TRUE(fs::exists(studio->sessions_folder() / "duet/export/duet-piece.bvh"));
  // In the unit asked (the default is the artist's phrase's: cm).
  r = studio->handle(get("/api/export", {{"session", "duet"}, {"units", "m"}}));
  ASSERT_EQ(r.status, 200) << r.body.substr(0, 300);
  EXPECT_EQ(r.body, format_bvh(clip_to_bvh(generate::export_piece(s).front().clip, {.metres_per_unit = 1})));
  expect_error(studio->handle(get("/api/export", {{"session", "duet"}, {"units", "yd"}})), 400, "units");
  // MP4: the piece as chor render draws it, kept beside the BVH.
  r = studio->handle(get("/api/export", {{"session", "duet"}, {"format", "mp4"}}));
  ASSERT_EQ(r.status, 200) << r.body.substr(0, 300);
  EXPECT_EQ(r.content_type, "video/mp4");
  EXPECT_EQ(r.download, "duet.mp4");
  ASSERT_GT(r.body.size(), 12u);
  EXPECT_EQ(r.body.substr(4, 4), "ftyp") << "an MP4 file";
  EXPECT_EQ(chor::read_file(studio->sessions_folder() / "duet/export/duet.mp4"), r.body);
  // The page renders it as a job, with progress up to every frame, then downloads that file.
  fs::remove(studio->sessions_folder() / "duet/export/duet.mp4");
  const serve::Response started = studio->handle(post("/api/sessions/duet/render", std::string("{}")));
  ASSERT_EQ(started.status, 202) << started.body;
  const json rendered = wait_job(started.json()["job"].get<long>());
  ASSERT_EQ(rendered["state"], "done") << rendered.dump();
  EXPECT_EQ(rendered["done"], rendered["total"]);
  EXPECT_EQ(rendered["total"].get<long>(), static_cast<long>(generate::export_piece(s).front().clip.frames()));
  EXPECT_EQ(rendered["result"]["download"], "/api/export?session=duet&format=mp4");
  EXPECT_TRUE(fs::exists(studio->sessions_folder() / "duet/export/duet.mp4"));
  expect_error(studio->handle(get("/api/export", {{"session", "duet"}, {"format", "exe"}})), 400, "format");
  EXPECT_EQ(studio->handle(get("/api/sessions")).json()["sessions"][0]["parts"], 3);
}

}  // namespace
}  // namespace chor::test
