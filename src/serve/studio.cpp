// The studio's route table and dispatch: every endpoint on one screen, and
// the one place that turns an exception into an answer. The handlers live by
// concern in paths.cpp, views.cpp, generation.cpp, sessions.cpp and exports.cpp.
#include "serve/studio.hpp"

#include <algorithm>
#include <exception>
#include <utility>

#include <fmt/format.h>

#include "common/errors.hpp"
#include "serve/fields.hpp"

namespace chor::serve {

namespace fs = std::filesystem;
using nlohmann::json;

Studio::Studio(StudioConfig config) : config_(std::move(config)) {
  if (config_.data.empty()) throw ParameterError("--data: give at least one data folder");
  for (const fs::path& d : config_.data) {
    std::error_code ec;
    fs::create_directories(d, ec);
    const fs::path root = fs::canonical(d, ec);
    if (ec || !fs::is_directory(root)) throw InputError(d.string(), 0, "", "is not a folder the studio can read");
    std::string label = root.filename().string();
    if (label.empty()) label = "data";
    for (int n = 2; std::any_of(folders_.begin(), folders_.end(), [&](const auto& f) { return f.label == label; }); ++n)
      label = fmt::format("{}-{}", root.filename().string(), n);
    folders_.push_back({label, root});
  }
  sessions_ = folders_.front().root / "sessions";
  fs::create_directories(sessions_);
  if (!config_.model.empty()) model_ = model::load_run(config_.model, config_.checkpoint);
  add_routes();
  jobs_ = std::make_unique<Jobs>();
}

Studio::~Studio() { jobs_->shutdown(); }

// Every endpoint. A session's actions are routes like any other: an unknown
// action is a 404, a known one with another method a 405.
void Studio::add_routes() {
  static const struct {
    const char* method;
    const char* pattern;
    StudioHandler handler;
  } api[] = {
      {"GET", "/api/status", &Studio::get_status},
      {"GET", "/api/files", &Studio::get_files},
      {"GET", "/api/clip", &Studio::get_clip},                       // ?path=LABEL/FILE[&clip=N][&fps=N][&units=U]
      {"POST", "/api/generate", &Studio::post_generate},             // {prime | leader, frames, variations, ...}: a job
      {"GET", "/api/jobs", &Studio::get_jobs},
      {"GET", "/api/jobs/{id}", &Studio::get_job},
      {"DELETE", "/api/jobs/{id}", &Studio::cancel_job},
      {"GET", "/api/sessions", &Studio::get_sessions},
      {"POST", "/api/sessions", &Studio::create_session},            // {name, mode, phrase}
      {"GET", "/api/sessions/{name}", &Studio::get_session},
      {"POST", "/api/sessions/{name}/choose", &Studio::choose},      // {part, variation}
      {"POST", "/api/sessions/{name}/add", &Studio::add_phrase},     // {phrase}
      {"POST", "/api/sessions/{name}/continue", &Studio::continue_session},  // settings: a job
      {"POST", "/api/sessions/{name}/render", &Studio::render_session},      // the MP4: a job
      // ?session=NAME[&format=bvh|mp4][&output=][&units=], or a partner job's ?job=ID[&dancer=][&units=]
      {"GET", "/api/export", &Studio::export_session},
  };
  for (const auto& r : api)
    api_routes_.add(r.method, r.pattern, [this, h = r.handler](const Request& q, const Captures& c) { return (this->*h)(q, c); });
  asset_routes_.add("GET", "/{file...}", [this](const Request& q, const Captures& c) { return static_file(q, c); });
}

std::vector<std::string> Studio::data_labels() const {
  std::vector<std::string> labels;
  for (const auto& f : folders_) labels.push_back(f.label);
  return labels;
}

Response Studio::handle(const Request& request) {
  try {
    if (request.body.size() > config_.limits.max_body)
      return error_response(413, fmt::format("the body is over {} bytes", config_.limits.max_body));
    return route(request);
  } catch (const HttpError& e) {
    return error_response(e.status(), e.what(), e.allow());
  } catch (const ParameterError& e) {
    return error_response(400, e.what());
  } catch (const InputError& e) {
    return error_response(400, e.what());
  } catch (const json::exception& e) {
    return error_response(400, fmt::format("bad JSON: {}", e.what()));
  } catch (const std::exception& e) {
    return error_response(500, fmt::format("internal error: {}", e.what()));
  } catch (...) {
    return error_response(500, "internal error");
  }
}

Response Studio::route(const Request& r) const {
  if (r.path.empty() || r.path[0] != '/') throw HttpError(400, "path: must start with /");
  return (r.path.starts_with("/api/") ? api_routes_ : asset_routes_).dispatch(r);
}

// ------------------------------------------------------------------- jobs

namespace {

long job_id(const Captures& c) { return whole_number("id", c.at("id"), 1, 1L << 40); }

}  // namespace

Response Studio::get_jobs(const Request&, const Captures&) { return json_response({{"jobs", jobs_->list()}}); }

Response Studio::get_job(const Request&, const Captures& c) {
  const long id = job_id(c);
  auto s = jobs_->status(id);
  if (!s) throw HttpError(404, fmt::format("job {}: no such job (finished jobs are kept a while only)", id));
  return json_response(*s);
}

Response Studio::cancel_job(const Request&, const Captures& c) {
  const long id = job_id(c);
  if (!jobs_->cancel(id)) throw HttpError(404, fmt::format("job {}: not queued or running", id));
  return json_response(*jobs_->status(id, false));
}

}  // namespace chor::serve
