// chor studio's request handling, without sockets: a Studio holds the model,
// the data folders it may read (and write sessions into) and the background
// jobs, and answers parsed requests with JSON (or file) responses. The HTTP
// wiring is in server.hpp; everything a client can send is checked here:
// paths (relative to a data folder, no "..", nothing that resolves outside),
// numbers (ranges with upper bounds), JSON bodies (malformed: 400).
#pragma once
#include <cstddef>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/utf8.hpp"
#include "generate/generate.hpp"
#include "render/stick_figure.hpp"
#include "serve/jobs.hpp"

namespace chor::serve {

// An answer other than 200, with the message the client sees.
class HttpError : public std::runtime_error {
 public:
  HttpError(int status, const std::string& message) : std::runtime_error(valid_utf8(message)), status_(status) {}
  int status() const { return status_; }

 private:
  int status_;
};

struct Request {
  std::string method = "GET";  // GET, POST, DELETE
  std::string path = "/";      // without the query: /api/files
  std::map<std::string, std::string> query;
  std::string body;
};

struct Response {
  int status = 200;
  std::string content_type = "application/json";
  std::string body;
  std::string download;  // a file name: the body is sent as an attachment
  nlohmann::json json() const { return nlohmann::json::parse(body, nullptr, false); }
};

// What one request may ask for.
struct Limits {
  std::size_t max_body = 1 << 20;         // bytes of a request body (the server answers 413 above)
  long max_frames = 3600;                 // frames a variation (2 minutes at 30 fps)
  int max_variations = 8;
  std::size_t max_clip_frames = 100000;   // the longest recording the viewer opens
  std::size_t max_listed = 5000;          // files /api/files lists
  std::size_t max_path = 1024;            // characters of a client's path
  std::size_t max_video_frames = 9000;    // frames an MP4 export draws (5 minutes at 30 fps)
};

struct StudioConfig {
  std::filesystem::path model;              // a run folder; empty: viewing only, no generation
  std::string checkpoint = "best";
  std::vector<std::filesystem::path> data;  // the folders the client sees; sessions go in data[0]/sessions
  std::filesystem::path assets;             // index.html, app.js, style.css, node_modules/three
  Limits limits;
};

class Studio {
 public:
  // Loads the model (InputError when it is unreadable), makes data[0]/sessions.
  explicit Studio(StudioConfig config);
  ~Studio();

  // Every answer, errors included ({"error": message} with 400, 404, 409, 413,
  // 503 or 500); never throws.
  Response handle(const Request& request);

  // A client's path "LABEL/rel/path" to the file it names inside data folder
  // LABEL (see data_labels()). HttpError 400 for an absolute path, "..", or a
  // path that resolves (symlinks included) outside the folder; 404 when missing.
  std::filesystem::path resolve(const std::string& client_path) const;

  // The names the client knows the data folders by (their folder names, made unique).
  std::vector<std::string> data_labels() const;
  std::filesystem::path sessions_folder() const { return sessions_; }
  const std::optional<generate::Model>& model() const { return model_; }
  const Limits& limits() const { return config_.limits; }
  Jobs& jobs() { return *jobs_; }

 private:
  struct DataFolder {
    std::string label;
    std::filesystem::path root;  // canonical
  };
  Response route(const Request& request);
  Response static_file(const std::string& url_path) const;
  nlohmann::json status() const;
  nlohmann::json files() const;
  nlohmann::json clip(const Request& request) const;
  Response generate(const nlohmann::json& body);
  nlohmann::json sessions() const;
  Response create_session(const nlohmann::json& body);
  Response session_action(const std::string& name, const std::string& action, const Request& request);
  Response export_session(const Request& request);
  Response export_video(const std::string& name, const std::filesystem::path& dir);
  static std::string video_name(const std::string& name);
  render::Scene video_scene(const std::string& name, const std::filesystem::path& dir) const;
  void render_video(const render::Scene& scene, const std::string& name, const std::filesystem::path& dir,
                    const JobProgress& progress) const;
  nlohmann::json session_view(const std::string& name) const;
  std::filesystem::path session_dir(const std::string& name) const;

  struct Prime;
  Prime read_prime_spec(const nlohmann::json& spec, bool file_only) const;
  Clip read_prime_clip(const Prime& prime) const;
  const generate::Model& need_model() const;
  generate::Settings read_settings(const nlohmann::json& body) const;

  // A session being changed: a second change of it is refused (409) meanwhile.
  class SessionLock;
  std::shared_ptr<SessionLock> lock_session(const std::string& name);

  StudioConfig config_;
  std::vector<DataFolder> folders_;
  std::filesystem::path sessions_;
  std::optional<generate::Model> model_;
  std::mutex busy_mutex_;
  std::set<std::string> busy_sessions_;
  std::unique_ptr<Jobs> jobs_;  // last: its worker stops before the rest goes
};

// Splits "a/b/c" into checked components: HttpError 400 naming `what` for an
// empty or over-long path, an absolute one, "." or ".." components, empty
// components, backslashes or control characters.
std::vector<std::string> checked_relative_path(const std::string& text, const std::string& what, std::size_t max_length);

}  // namespace chor::serve
