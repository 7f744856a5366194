// A studio for the serve tests: a scratch data folder (sessions go there),
// the shared CMU recordings as a second, read-only one, a tiny trained model
// and a stand-in front end.
#pragma once
#include <chrono>
#include <filesystem>
#include <memory>
#include <string>
#include <thread>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "serve/studio.hpp"
#include "test_util.hpp"
#include "tiny_run.hpp"

namespace chor::test {

inline serve::Request get(const std::string& path, std::map<std::string, std::string> query = {}) {
  return {"GET", path, std::move(query), ""};
}
inline serve::Request post(const std::string& path, const std::string& body) { return {"POST", path, {}, body}; }
inline serve::Request post(const std::string& path, const nlohmann::json& body) { return post(path, body.dump()); }

inline nlohmann::json salsa_phrase(const std::string& file, long begin, long end) {
  return {{"path", "cmu-dance/salsa/" + file}, {"begin", begin}, {"end", end}, {"fps", 60}};
}

// An error answer: its status, and words its message holds.
inline void expect_error(const serve::Response& r, int status, const std::string& words) {
  EXPECT_EQ(r.status, status) << r.body;
  const nlohmann::json j = r.json();
  ASSERT_TRUE(j.is_object() && j.contains("error")) << r.body;
  EXPECT_NE(j["error"].get<std::string>().find(words), std::string::npos) << j["error"];
}

struct StudioFixture : ::testing::Test {
  static inline std::unique_ptr<TempDir> shared;  // the run, trained once for all the serve suites
  static inline std::filesystem::path run;
  TempDir data, assets;
  std::unique_ptr<serve::Studio> studio;

  static void SetUpTestSuite() {
    if (shared) return;
    shared = std::make_unique<TempDir>();
    run = train_tiny_run(shared->path, false);
  }

  void SetUp() override {
    assets.file("index.html", "<!doctype html><title>chor studio</title>");
    std::filesystem::create_directories(assets.path / "node_modules/three/build");
    std::filesystem::create_directories(assets.path / "node_modules/three/examples/jsm");
    assets.file("node_modules/three/build/three.module.js", "export {};");
    assets.file("node_modules/three/package.json", "{}");
    studio = std::make_unique<serve::Studio>(config());
  }

  serve::StudioConfig config(bool with_model = true) const {
    serve::StudioConfig c;
    if (with_model) c.model = run;
    c.data = {data.path, std::filesystem::path(CHOR_SHARED_DATA) / "cmu-dance"};
    c.assets = assets.path;
    c.limits.max_body = 64 * 1024;
    return c;
  }

  std::string label() const { return studio->data_labels().front(); }

  // Waits for a job of `on` (the fixture's studio unless given) to finish; its last status.
  nlohmann::json wait_job(long id) { return wait_job(*studio, id); }
  static nlohmann::json wait_job(serve::Studio& on, long id) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
    for (;;) {
      const serve::Response r = on.handle(get("/api/jobs/" + std::to_string(id)));
      EXPECT_EQ(r.status, 200) << r.body;
      const nlohmann::json j = r.json();
      const std::string state = j.value("state", "");
      if (state != "queued" && state != "running") return j;
      if (std::chrono::steady_clock::now() > deadline) {
        ADD_FAILURE() << "job " << id << " did not finish";
        return j;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
};

}  // namespace chor::test
