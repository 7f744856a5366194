// The studio under a soak, over real HTTP: 10,000 mixed requests from five
// client threads. Two send cheap valid requests and malformed ones (bad JSON,
// bodies that are not UTF-8, huge and odd query values, unknown paths,
// traversal, wrong methods); two run generation jobs, a third of them long
// and cancelled while they run; one works three sessions (continue, cancel,
// choose, add, export). Every request must get an answer below 500, memory
// must stay bounded, and every session folder must read back whole with no
// temporary left beside it.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <httplib.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <semaphore>
#include <string>
#include <thread>
#include <vector>

#include "generate/session.hpp"
#include "server_fixture.hpp"

namespace chor::test {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

constexpr long kRequests = 10000;
// 200 MiB over the resident size before the soak (here it peaks about 90 MiB
// over). Under AddressSanitizer freed memory waits in its quarantine (256 MiB
// by default) before it is reused, so that build's bound adds it.
#if defined(__SANITIZE_ADDRESS__)
constexpr long kMemoryBoundKib = (200 + 256) * 1024;
#else
constexpr long kMemoryBoundKib = 200 * 1024;
#endif

// A field of /proc/self/status in KiB (VmRSS: now, VmHWM: the peak).
long status_kib(const std::string& key) {
  std::ifstream in("/proc/self/status");
  for (std::string line; std::getline(in, line);)
    if (line.rfind(key + ":", 0) == 0) return std::stol(line.substr(key.size() + 1));
  return -1;
}

// What the clients saw: every answer is counted, the first failures kept.
struct Tally {
  std::atomic<long> sent{0}, cancelled{0}, finished{0};
  std::mutex mutex;
  std::vector<std::string> failures;

  void fail(const std::string& why) {
    std::lock_guard lock(mutex);
    if (failures.size() < 20) failures.push_back(why);
  }
  // The answer as a JSON object ({} when there is none or it is not JSON).
  json note(const std::string& what, const httplib::Result& r) {
    ++sent;
    if (!r) {
      fail(what + ": no answer (" + httplib::to_string(r.error()) + ")");
      return json::object();
    }
    if (r->status >= 500) fail(fmt::format("{}: {} {}", what, r->status, r->body.substr(0, 200)));
    if (r->body.find("root:") != std::string::npos) fail(what + ": a file from outside the data folders came back");
    const json j = json::parse(r->body, nullptr, false);
    return j.is_object() ? j : json::object();
  }
};

httplib::Client connect(int port) {
  httplib::Client c("127.0.0.1", port);
  c.set_keep_alive(true);
  c.set_tcp_nodelay(true);  // else every POST waits on a delayed ACK (about 90 ms here)
  c.set_read_timeout(60, 0);
  return c;
}

// The cheap and malformed requests, sent in turn.
struct Probe {
  std::string what, method, path;
  httplib::Params query;
  std::string body;
};

// Valid requests, unknown paths, traversal and wrong methods ("METHOD PATH");
// bodies that are not JSON, not UTF-8, too large or of the wrong types; odd
// query values.
const std::vector<Probe>& probes() {
  static const std::vector<Probe> all = [] {
    std::vector<Probe> p;
    for (const std::string line :
         {"GET /api/status", "GET /api/jobs", "GET /api/sessions", "GET /", "GET /three/build/three.module.js",
          "GET /api/nothing/\xe2\x98\x83", "GET /%2e%2e/%2e%2e/%2e%2e/etc/passwd", "DELETE /api/status",
          "PUT /api/generate", "GET /api/jobs/abc", "DELETE /api/jobs/999999", "GET /api/sessions/soak-0/choose"}) {
      const std::size_t space = line.find(' ');
      p.push_back({line, line.substr(0, space), line.substr(space + 1), {}, "{}"});
    }
    const std::pair<std::string, std::string> bodies[] = {
        {"/api/generate", "{\"frames\": "},
        {"/api/sessions", "\xff\xfe{\xfd}"},
        {"/api/generate", "{\"prime\": {\"path\": \"\xc3\x28\"}}"},
        {"/api/generate", std::string(70 * 1024, '{')},
        {"/api/sessions/soak-0/choose", "{\"part\": 5, \"variation\": \"x\"}"}};
    for (const auto& [path, body] : bodies)
      p.push_back({"POST " + path + " " + body.substr(0, 20), "POST", path, {}, body});
    const std::string salsa = "cmu-dance/salsa/01.bvh";
    for (const httplib::Params& query :
         {httplib::Params{{"path", std::string(5000, 'a')}},
          httplib::Params{{"path", salsa}, {"fps", "99999999999999999999"}},
          httplib::Params{{"path", salsa}, {"units", "\x01\xff"}}, httplib::Params{{"path", "../../../etc/passwd"}}})
      p.push_back({"GET /api/clip?" + query.rbegin()->second.substr(0, 20), "GET", "/api/clip", query, ""});
    return p;
  }();
  return all;
}

httplib::Result send(httplib::Client& c, const Probe& p) {
  if (p.method == "POST") return c.Post(p.path, p.body, "application/json");
  if (p.method == "PUT") return c.Put(p.path, p.body, "application/json");
  if (p.method == "DELETE") return c.Delete(p.path);
  return c.Get(p.path, p.query, {});
}

// Request i of the mix; now and then the file list and a whole clip (heavier).
void noise(httplib::Client& c, Tally& t, long i) {
  const Probe& p = probes()[static_cast<std::size_t>(i) % probes().size()];
  t.note(p.what, send(c, p));
  if (i % 500 == 7) t.note("the file list", send(c, {"", "GET", "/api/files", {}, ""}));
  if (i % 2500 == 11)
    t.note("a whole clip", send(c, {"", "GET", "/api/clip", {{"path", "cmu-dance/salsa/01.bvh"}, {"fps", "60"}}, ""}));
}

// Follows a job until it is no longer queued or running (or forgotten: finished
// long enough ago); cancels it once it runs when asked. Its last state.
std::string follow(httplib::Client& c, Tally& t, long id, bool cancel) {
  const auto deadline = Clock::now() + std::chrono::seconds(60);
  bool asked = false;
  for (;;) {
    const httplib::Result r = c.Get(fmt::format("/api/jobs/{}", id));
    const json j = t.note("GET /api/jobs/ID", r);
    if (r && r->status == 404) return "forgotten";
    const std::string state = j.value("state", "");
    if (state != "queued" && state != "running") return state;
    if (cancel && !asked && state == "running") {
      t.note("DELETE /api/jobs/ID", c.Delete(fmt::format("/api/jobs/{}", id)));
      asked = true;
    }
    if (Clock::now() > deadline) {
      t.fail(fmt::format("job {} was still {} after a minute", id, state));
      return state;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
}

// At most as many jobs outstanding as the studio queues (4), so that a full
// queue's 503 can only mean a job the studio lost count of.
using Slots = std::counting_semaphore<4>;

// Submits a job (body to path) in a slot and follows it; its last state.
std::string run_job(httplib::Client& c, Tally& t, Slots& slots, const std::string& path, const json& body,
                    bool cancel) {
  slots.acquire();
  const httplib::Result r = c.Post(path, body.dump(), "application/json");
  const json answer = t.note("POST " + path, r);
  std::string state = "refused";
  if (r && r->status == 202) state = follow(c, t, answer.value("job", 0L), cancel);
  slots.release();
  if (state == "cancelled") ++t.cancelled;
  if (state == "done") ++t.finished;
  return state;
}

void generations(int port, Tally& t, Slots& slots, int seed) {
  httplib::Client c = connect(port);
  for (int k = 0; k < 12; ++k) {
    const bool cancel = k % 3 == 0;  // long enough to be running when the cancel comes
    const json body = {{"prime", salsa_phrase("01.bvh", 0, 60)},
                       {"frames", cancel ? 3600 : 12},
                       {"variations", 2},
                       {"seed", seed * 100 + k}};
    run_job(c, t, slots, "/api/generate", body, cancel);
  }
}

// Three sessions, each moved on as its view says: the artist's phrase when it
// is the artist's turn, else the model's (every other one cancelled), chosen.
void sessions(int port, Tally& t, Slots& slots) {
  httplib::Client c = connect(port);
  for (int s = 0; s < 3; ++s) {
    const json body = {
        {"name", fmt::format("soak-{}", s)}, {"mode", "alternating"}, {"phrase", salsa_phrase("01.bvh", 0, 90)}};
    t.note("POST /api/sessions", c.Post("/api/sessions", body.dump(), "application/json"));
  }
  for (int step = 0; step < 18; ++step) {
    const std::string name = fmt::format("soak-{}", step % 3), at = "/api/sessions/" + name;
    const json next = t.note("GET " + at, c.Get(at)).value("next", json::object());
    if (next.value("human", false)) {
      const json phrase = {{"phrase", salsa_phrase("02.bvh", 0, 60)}};
      t.note("POST add", c.Post(at + "/add", phrase.dump(), "application/json"));
      continue;
    }
    const bool cancel = step % 2 == 1;
    const json settings = {{"frames", cancel ? 3600 : 10}, {"variations", 2}, {"seed", step}};
    if (run_job(c, t, slots, at + "/continue", settings, cancel) == "done") {
      const json choice = {{"part", next.value("id", "")}, {"variation", 2}};
      t.note("POST choose", c.Post(at + "/choose", choice.dump(), "application/json"));
    }
    if (step % 4 == 0) t.note("GET /api/export", c.Get("/api/export", httplib::Params{{"session", name}}, {}));
  }
}

using StudioSoak = ServeHttp;

TEST_F(StudioSoak, TenThousandMixedRequestsAllAnsweredInBoundedMemory) {
  const long rss_before = status_kib("VmRSS");
  ASSERT_GT(rss_before, 0) << "no VmRSS in /proc/self/status";
  const auto start = Clock::now();
  Tally tally;
  Slots slots(4);
  std::vector<std::thread> clients;
  for (int n = 0; n < 2; ++n)
    clients.emplace_back([&, n] {
      httplib::Client c = connect(port);
      for (long i = n; tally.sent < kRequests; i += 2) noise(c, tally, i);
    });
  for (int n = 0; n < 2; ++n) clients.emplace_back([&, n] { generations(port, tally, slots, n); });
  clients.emplace_back([&] { sessions(port, tally, slots); });
  for (std::thread& t : clients) t.join();
  const double seconds = std::chrono::duration<double>(Clock::now() - start).count();

  for (const std::string& f : tally.failures) ADD_FAILURE() << f;
  EXPECT_GE(tally.sent, kRequests);
  EXPECT_LT(seconds, 60) << "the soak takes seconds (3 s on a loaded 2-core machine)";
  EXPECT_GT(tally.finished, 0) << "no job finished";
  EXPECT_GT(tally.cancelled, 0) << "no job was cancelled";
  httplib::Client c = connect(port);
  const auto health = c.Get("/api/status");
  ASSERT_TRUE(health) << "the studio stopped answering";
  EXPECT_EQ(health->status, 200);
  const auto list = c.Get("/api/sessions");
  ASSERT_TRUE(list && list->status == 200);
  EXPECT_EQ(json::parse(list->body)["sessions"].size(), 3u) << list->body;

  // Memory: the peak during the soak over the resident size before it.
  const long peak = status_kib("VmHWM"), rss_after = status_kib("VmRSS");
  RecordProperty("seconds", fmt::format("{:.1f}", seconds));
  RecordProperty("requests", std::to_string(tally.sent.load()));
  RecordProperty("peak_rss_kib", std::to_string(peak));
  RecordProperty("rss_before_kib", std::to_string(rss_before));
  RecordProperty("rss_after_kib", std::to_string(rss_after));
  std::cout << fmt::format(
      "soak: {} requests in {:.1f} s ({} jobs done, {} cancelled); RSS {} MiB before, {} MiB after, "
      "peak {} MiB\n",
      tally.sent.load(), seconds, tally.finished.load(), tally.cancelled.load(), rss_before / 1024, rss_after / 1024,
      peak / 1024);
  EXPECT_LT(peak - rss_before, kMemoryBoundKib) << "the peak grew by more than " << kMemoryBoundKib / 1024 << " MiB";
  EXPECT_LT(rss_after - rss_before, kMemoryBoundKib) << "the resident size grew by more than the bound";

  // Every session folder whole: the library reads it back, no temporary beside or inside it.
  int folders = 0;
  for (const auto& e : fs::recursive_directory_iterator(studio->sessions_folder()))
    EXPECT_EQ(e.path().filename().string().find(".tmp-"), std::string::npos) << "left behind: " << e.path();
  for (const auto& e : fs::directory_iterator(studio->sessions_folder())) {
    ++folders;
    EXPECT_NO_THROW((void)generate::load_session(e.path())) << e.path();
  }
  EXPECT_EQ(folders, 3);
}

}  // namespace
}  // namespace chor::test
