// The studio's Live panel (issue 31): chor live's work started and stopped
// from the page, on a thread of its own, and what it takes and sends shown as
// it happens. POST /api/live starts it ({"listen": "[HOST:]PORT", "osc":
// "HOST:PORT" or none, "mode", "input", "pause", "hold", "follow",
// "variations", "seed"}: chor live's flags), GET /api/live says how it stands,
// DELETE /api/live stops it and answers its stats. The server streams its
// moments to the page as server-sent events (GET /api/live/events, server.cpp):
// the latest one whenever there is a new one, so a slow page skips frames
// rather than falling behind.
#pragma once
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "model/model.hpp"
#include "serve/http.hpp"
#include "serve/routes.hpp"

namespace chor::serve {

class LiveSession;

class LiveHandlers {
 public:
  LiveHandlers(const std::optional<model::Model>& model, const Limits& limits);
  ~LiveHandlers();  // stops the work, if it runs
  LiveHandlers(const LiveHandlers&) = delete;
  LiveHandlers& operator=(const LiveHandlers&) = delete;
  void add_routes(RouteTable& table);

  // The event after number `seen` (its number and its "data:" text, JSON), waiting
  // at most `timeout` for one; none if nothing newer came.
  std::optional<std::pair<long, std::string>> next_event(long seen, std::chrono::milliseconds timeout);

 private:
  Response start(const Request& request, const Captures& captures);
  Response get(const Request& request, const Captures& captures);
  Response stop(const Request& request, const Captures& captures);
  nlohmann::json state() const;  // with mutex_ held
  void finish();                 // stops and joins the work; with control_ held, mutex_ not

  const std::optional<model::Model>& model_;
  const Limits& limits_;
  std::mutex control_;             // one start or stop at a time
  mutable std::mutex mutex_;       // the state below, which the work's thread writes too
  std::condition_variable moved_;  // a new moment
  std::unique_ptr<LiveSession> session_;
  std::thread worker_;
  std::atomic<bool> stopping_{false};
  bool running_ = false;
  int port_ = 0;
  std::string mode_;
  nlohmann::json report_;  // the last run's stats, or null
  std::string error_;      // why the last run ended early, if it did
  // The latest moment, as the watcher left it.
  long moment_ = 0, frames_in_ = 0, frames_sent_ = 0, index_ = 0;
  std::vector<float> dancer_, model_frames_;
  int streams_ = 0;
};

}  // namespace chor::serve
