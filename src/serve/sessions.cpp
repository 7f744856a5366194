// Collaborative sessions through the studio: the list, one session's view
// (its parts, the piece, the latest candidates), and the actions the route
// table names (create, choose, add, continue), each holding the session's
// lock so that two changes of one session never interleave.
#include "serve/sessions.hpp"

#include <algorithm>
#include <regex>

#include <fmt/format.h>

#include "common/atomic_file.hpp"
#include "generate/session.hpp"
#include "motion/clip_store.hpp"
#include "serve/fields.hpp"
#include "serve/paths.hpp"
#include "serve/views.hpp"

namespace chor::serve {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const std::regex& session_name_pattern() {
  static const std::regex pattern("[A-Za-z0-9][A-Za-z0-9_-]{0,63}");
  return pattern;
}

std::string check_session_name(const std::string& name) {
  if (!std::regex_match(name, session_name_pattern()))
    throw HttpError(400, fmt::format("session name '{}': use 1 to 64 letters, digits, '-' or '_' (a letter or digit first)",
                                     name.substr(0, 80)));
  return name;
}

}  // namespace

class SessionHandlers::SessionLock {
 public:
  SessionLock(SessionHandlers& s, std::string name) : handlers_(s), name_(std::move(name)) {}
  ~SessionLock() {
    std::lock_guard lock(handlers_.busy_mutex_);
    handlers_.busy_sessions_.erase(name_);
  }

 private:
  SessionHandlers& handlers_;
  std::string name_;
};

std::shared_ptr<SessionHandlers::SessionLock> SessionHandlers::lock_session(const std::string& name) {
  std::lock_guard lock(busy_mutex_);
  if (!busy_sessions_.insert(name).second)
    throw HttpError(409, fmt::format("session {} is busy (a generation or change is running); try again when it is done", name));
  return std::make_shared<SessionLock>(*this, name);
}

fs::path session_dir(const fs::path& sessions, const std::string& name) {
  const fs::path dir = sessions / check_session_name(name);
  if (!fs::exists(dir / "session.json")) throw HttpError(404, fmt::format("session {}: no such session", name));
  if (!canonical_inside(dir, sessions)) throw HttpError(400, fmt::format("session {}: leads outside the sessions folder", name));
  return dir;
}

json list_sessions(const fs::path& sessions) {
  json list = json::array();
  std::error_code ec;
  for (fs::directory_iterator it(sessions, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (!std::regex_match(name, session_name_pattern()) || !fs::exists(it->path() / "session.json")) continue;
    try {
      const json j = read_json_file(it->path() / "session.json");
      list.push_back({{"name", name}, {"mode", j.value("mode", "")}, {"parts", j.at("parts").size()}});
    } catch (const std::exception&) {
      list.push_back({{"name", name}, {"error", "session.json is unreadable"}});
    }
  }
  std::sort(list.begin(), list.end(), [](const json& a, const json& b) { return a["name"] < b["name"]; });
  return {{"sessions", list}};
}

json SessionHandlers::session_view(const std::string& name) const {
  const generate::Session s = generate::load_session(session_dir(sessions_, name));
  json view = generate::session_to_json(s);
  view["name"] = name;
  view["next"] = {{"id", s.next_id()}, {"human", s.next_is_human()}};
  view["skeleton"] = skeleton_view(s.parts.front().chosen_clip.skeleton);
  json outputs = json::array();
  for (const generate::ExportedClip& e : generate::export_piece(s)) {
    json segments = json::array();
    for (const auto& seg : e.segments) segments.push_back({{"id", seg.id}, {"begin", seg.begin}, {"end", seg.end}});
    outputs.push_back({{"name", e.clip.name},
                       {"frames", e.clip.frames()},
                       {"segments", segments},
                       {"positions", positions_json(e.clip.positions)}});
  }
  view["outputs"] = outputs;
  const generate::Part& last = s.parts.back();
  json candidates = json::array();
  if (last.kind == generate::PartKind::Model)  // the latest model part's variations, to choose from
    for (const generate::Candidate& c : last.candidates)
      candidates.push_back({{"variation", c.variation}, {"positions", positions_json(load_clip(s.dir / c.clip).positions)}});
  view["candidates"] = {{"part", last.id}, {"variations", candidates}};
  return view;
}

void SessionHandlers::add_routes(RouteTable& table) {
  using H = SessionHandlers;
  table.add("GET", "/api/sessions", member_handler(*this, &H::get_sessions));
  table.add("POST", "/api/sessions", member_handler(*this, &H::create_session));               // {name, mode, phrase}
  table.add("GET", "/api/sessions/{name}", member_handler(*this, &H::get_session));
  table.add("POST", "/api/sessions/{name}/choose", member_handler(*this, &H::choose));         // {part, variation}
  table.add("POST", "/api/sessions/{name}/add", member_handler(*this, &H::add_phrase));        // {phrase}
  table.add("POST", "/api/sessions/{name}/continue", member_handler(*this, &H::continue_session));  // settings: a job
}

Response SessionHandlers::get_sessions(const Request&, const Captures&) const {
  return json_response(list_sessions(sessions_));
}

Response SessionHandlers::get_session(const Request&, const Captures& c) const {
  return json_response(session_view(check_session_name(c.at("name"))));
}

// {name, mode, phrase: {path, begin, end, [fps], [units]}}: the artist's first phrase.
Response SessionHandlers::create_session(const Request& r, const Captures&) {
  const json body = parse_body(r.body);
  const model::Model& model = need_model(model_);
  const std::string name = check_session_name(string_field(body, "name"));
  const generate::SessionMode mode = generate::parse_session_mode(string_field(body, "mode"));
  const json* spec = field(body, "phrase");
  if (!spec) throw HttpError(400, "phrase: missing ({path, begin, end}: the artist's first phrase)");
  const Prime p = primes_.read_spec(*spec, true);
  const auto lock = lock_session(name);
  const fs::path dir = sessions_ / name;
  if (fs::exists(dir / "session.json")) throw HttpError(409, fmt::format("session {} exists; pick another name", name));
  generate::create_session(dir, model, mode, p.source());
  return json_response(session_view(name), 201);
}

// {part, variation}: that variation of a model part goes in the piece.
Response SessionHandlers::choose(const Request& r, const Captures& c) {
  const std::string& name = c.at("name");
  const fs::path dir = session_dir(sessions_, name);
  const json body = parse_body(r.body);
  const std::string part = string_field(body, "part");
  const int variation = static_cast<int>(int_field(body, "variation", {}, 1, 1024));
  const auto lock = lock_session(name);
  generate::Session s = generate::load_session(dir);
  generate::choose(s, part, variation);
  return json_response(session_view(name));
}

// {phrase}: the artist's next phrase.
Response SessionHandlers::add_phrase(const Request& r, const Captures& c) {
  const std::string& name = c.at("name");
  const fs::path dir = session_dir(sessions_, name);
  const json body = parse_body(r.body);
  const json* spec = field(body, "phrase");
  if (!spec) throw HttpError(400, "phrase: missing ({path, begin, end})");
  const Prime p = primes_.read_spec(*spec, true);
  const auto lock = lock_session(name);
  generate::Session s = generate::load_session(dir);
  generate::add_human(s, need_model(model_), p.source());
  return json_response(session_view(name));
}

// Settings as /api/generate's: the model's next part, as a job that holds the session.
Response SessionHandlers::continue_session(const Request& r, const Captures& c) {
  const std::string& name = c.at("name");
  const fs::path dir = session_dir(sessions_, name);
  const json body = parse_body(r.body);
  const generate::Settings settings = read_settings(body, limits_);
  const model::Model& model = need_model(model_);
  auto lock = lock_session(name);
  {
    const generate::Session s = generate::load_session(dir);  // refuse now what would fail in the job
    generate::check_session_model(s, model);
    if (s.next_is_human())
      throw HttpError(409, fmt::format("session {}: the artist's {} comes next (add a phrase), not the model's", name,
                                       s.next_id()));
  }
  const OscPlayback osc = read_osc(body);  // last: it resolves the host, which a refused request need not
  return submitted(jobs_.submit("continue", [this, name, dir, settings, osc, lock](const JobProgress& progress) mutable {
    generate::Session s = generate::load_session(dir);
    generate::continue_model(s, *model_, settings, osc.generating(progress));
    json view = session_view(name);
    lock.reset();  // saved: the session may change while the new part plays
    osc.play(s.parts.back().chosen_clip, s.fps, progress);
    return view;
  }));
}

}  // namespace chor::serve
