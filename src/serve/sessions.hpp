// Collaborative sessions through the studio: named folders in the sessions
// folder (DATA0/sessions), listed and found here for every handler, and
// changed only by SessionHandlers, which holds each session's lock while it
// changes it.
#pragma once
#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <utility>

#include <nlohmann/json.hpp>

#include "generate/generate.hpp"
#include "serve/generation.hpp"
#include "serve/http.hpp"
#include "serve/jobs.hpp"
#include "serve/routes.hpp"

namespace chor::serve {

// Session NAME's folder in `sessions`: HttpError 400 for a name that is not
// [A-Za-z0-9][A-Za-z0-9_-]{0,63} or leads outside, 404 when it holds no session.json.
std::filesystem::path session_dir(const std::filesystem::path& sessions, const std::string& name);

// {"sessions": [{name, mode, parts} or {name, error}]}, by name.
nlohmann::json list_sessions(const std::filesystem::path& sessions);

// GET/POST /api/sessions (the list; create), GET /api/sessions/{name} (its
// view: parts, the piece, the latest candidates), and its actions choose,
// add and continue (a job). A session being changed is busy: a second change
// meanwhile is refused with 409.
class SessionHandlers {
 public:
  SessionHandlers(std::filesystem::path sessions, const PrimeReader& primes,
                  const std::optional<model::Model>& model, const Limits& limits, Jobs& jobs)
      : sessions_(std::move(sessions)), primes_(primes), model_(model), limits_(limits), jobs_(jobs) {}
  void add_routes(RouteTable& table);

 private:
  Response get_sessions(const Request& request, const Captures& captures) const;
  Response create_session(const Request& request, const Captures& captures);
  Response get_session(const Request& request, const Captures& captures) const;
  Response choose(const Request& request, const Captures& captures);
  Response add_phrase(const Request& request, const Captures& captures);
  Response continue_session(const Request& request, const Captures& captures);

  nlohmann::json session_view(const std::string& name) const;

  // A session being changed: a second change of it is refused (409) meanwhile.
  class SessionLock;
  std::shared_ptr<SessionLock> lock_session(const std::string& name);

  const std::filesystem::path sessions_;
  const PrimeReader& primes_;
  const std::optional<model::Model>& model_;
  const Limits& limits_;
  Jobs& jobs_;
  std::mutex busy_mutex_;
  std::set<std::string> busy_sessions_;
};

}  // namespace chor::serve
