// The studio's Live panel (serve/live_panel.hpp) over its real HTTP server:
// POST /api/live starts chor live's work on a free port, frames sent to it
// over OSC come back as server-sent events (the dancer and the model's
// answer), DELETE stops it with its stats; a second start while it runs, a
// stop when it does not, a bad field and a studio without a model are refused.
#include <atomic>
#include <chrono>
#include <mutex>
#include <string>
#include <thread>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "generate/osc_sender.hpp"
#include "motion/import.hpp"
#include "server_fixture.hpp"
#include "tiny_run.hpp"

namespace chor::test {
namespace {

using nlohmann::json;

struct StudioLive : ServeHttp {};

TEST_F(StudioLive, StartsFromThePageStreamsTheDancerAndTheAnswerAndStops) {
  httplib::Client c = client();
  auto started = c.Post("/api/live", R"({"listen": "127.0.0.1:0", "mode": "shadow", "hold": 0.5})", "application/json");
  ASSERT_TRUE(started);
  ASSERT_EQ(started->status, 200) << started->body;
  const json live = json::parse(started->body)["live"];
  EXPECT_EQ(live["running"], true);
  EXPECT_EQ(live["mode"], "shadow");
  EXPECT_EQ(live["skeleton"]["joints"].size(), 25u);
  const int port = live["port"];
  ASSERT_GT(port, 0);
  auto again = c.Post("/api/live", R"({"listen": "127.0.0.1:0"})", "application/json");
  ASSERT_TRUE(again);
  EXPECT_EQ(again->status, 409) << again->body;

  // The event stream, read on a thread of its own until an event holds both dancers.
  std::mutex m;
  json both;
  std::atomic<int> events{0};
  std::thread reader([&] {
    httplib::Client events_client("127.0.0.1", this->port);
    events_client.set_read_timeout(30, 0);
    std::string buffer;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
    events_client.Get("/api/live/events", [&](const char* data, std::size_t size) {
      if (std::chrono::steady_clock::now() > deadline) return false;  // fails below, never hangs
      buffer.append(data, size);
      for (std::size_t end; (end = buffer.find("\n\n")) != std::string::npos; buffer.erase(0, end + 2)) {
        if (buffer.rfind("data: ", 0) != 0) continue;  // a comment between events
        ++events;
        const json e = json::parse(buffer.substr(6, end - 6));
        if (!e["dancer"].is_null() && !e["model"].empty()) {
          std::lock_guard lock(m);
          both = e;
          return false;
        }
      }
      return true;
    });
  });
  // Two seconds of a salsa dancer at 30 fps, as chor replay sends them.
  const Clip dancer = import_clip(salsa("02.bvh"), salsa_options());
  generate::OscSender sender("127.0.0.1:" + std::to_string(port), "--osc");
  for (long i = 0; i < 60; ++i) {
    sender.send_frame(i, static_cast<double>(i) / 30, 1, dancer.skeleton, dancer.frame(static_cast<std::size_t>(i)));
    std::this_thread::sleep_for(std::chrono::milliseconds(33));
  }
  reader.join();
  {
    std::lock_guard lock(m);
    ASSERT_FALSE(both.is_null()) << events.load() << " events, none with the dancer and the model";
    EXPECT_EQ(both["dancer"].size(), 75u);
    EXPECT_EQ(both["model"].size(), 1u);
    EXPECT_EQ(both["model"][0].size(), 75u);
    EXPECT_EQ(both["running"], true);
  }
  auto stopped = c.Delete("/api/live");
  ASSERT_TRUE(stopped);
  ASSERT_EQ(stopped->status, 200) << stopped->body;
  const json report = json::parse(stopped->body)["live"]["report"];
  EXPECT_EQ(json::parse(stopped->body)["live"]["running"], false);
  EXPECT_EQ(report["frames_in"], 60) << report.dump();
  EXPECT_GE(report["frames_out"].get<long>(), 60 - 31) << report.dump();
  auto twice = c.Delete("/api/live");
  ASSERT_TRUE(twice);
  EXPECT_EQ(twice->status, 409) << twice->body;
}

TEST_F(StudioLive, ABadFieldOrAStudioWithoutAModelIsRefused) {
  expect_error(studio->handle(post("/api/live", json{{"mode", "dance"}})), 400, "'dance' is not a mode");
  expect_error(studio->handle(post("/api/live", json{{"listen", "99999"}})), 400, "'99999' has port");
  expect_error(studio->handle(post("/api/live", json{{"mode", "partner"}, {"listen", "127.0.0.1:0"}})), 400,
               "is a solo model");
  expect_error(studio->handle(post("/api/live", json{{"pause", -1}})), 400, "pause");
  expect_error(studio->handle(post("/api/live", json{{"listen", 9001}})), 400, "listen");
  EXPECT_EQ(studio->handle(get("/api/live")).json()["live"]["running"], false);
  serve::Studio viewing(config(false));
  expect_error(viewing.handle(post("/api/live", json{{"listen", "127.0.0.1:0"}})), 409, "has no model");
}

}  // namespace
}  // namespace chor::test
