// chor studio's request handling, without sockets: a Studio holds the model,
// the data folders it may read (and write sessions into) and the background
// jobs, and answers parsed requests with JSON (or file) responses. The HTTP
// wiring is in server.hpp; everything a client can send is checked here:
// paths (relative to a data folder, no "..", nothing that resolves outside:
// paths.hpp), numbers (ranges with upper bounds) and JSON bodies (malformed:
// 400: fields.hpp), BVH length units (m, cm, mm, in, ft).
//
// The endpoints are one route table (studio.cpp); their handlers live by
// concern: paths.cpp (data files, the front end), views.cpp (status, file
// list, a clip), generation.cpp (primes, settings, the generate job),
// partners.cpp (a partner model's job: K followers for a leader),
// sessions.cpp, exports.cpp (BVH and MP4).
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

#include "generate/generate.hpp"
#include "render/stick_figure.hpp"
#include "serve/http.hpp"
#include "serve/jobs.hpp"
#include "serve/paths.hpp"
#include "serve/routes.hpp"

namespace chor::generate {
class OscSender;
}

namespace chor::serve {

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
  std::filesystem::path assets;             // index.html, app.js, view.js, style.css, node_modules/three
  Limits limits;
};

class Studio {
 public:
  // Loads the model (InputError when it is unreadable), makes data[0]/sessions.
  explicit Studio(StudioConfig config);
  ~Studio();

  // Every answer, errors included ({"error": message} with 400, 404, 405 (with
  // Allow), 409, 413, 503 or 500); never throws.
  Response handle(const Request& request);

  // A client's path "LABEL/rel/path" to the file it names inside data folder
  // LABEL (see data_labels()). HttpError 400 for an absolute path, "..", or a
  // path that resolves (symlinks included) outside the folder; 404 when missing.
  std::filesystem::path resolve(const std::string& client_path) const;

  // The names the client knows the data folders by (their folder names, made unique).
  std::vector<std::string> data_labels() const;
  std::filesystem::path sessions_folder() const { return sessions_; }
  const std::optional<model::Model>& model() const { return model_; }
  const Limits& limits() const { return config_.limits; }
  Jobs& jobs() { return *jobs_; }

 private:
  struct DataFolder {
    std::string label;
    std::filesystem::path root;  // canonical
  };
  // A phrase a request names: a file (or a corpus's clip), its frames, its
  // rate (as --fps-in) and its BVH length unit (the library's default: cm).
  struct Prime {
    std::filesystem::path file;
    std::optional<std::size_t> corpus_clip;
    generate::FrameRange range;
    std::vector<std::string> fps_in;
    std::string units;
    std::string field = "prime";  // the body's field it came from, for errors
    generate::PhraseSource source() const { return {file, range, fps_in, units, {}}; }
  };
  // A job's optional OSC output (the request's "osc": HOST:PORT): once generated,
  // the first variation plays at the model's rate; the job runs, and can be
  // cancelled, until it has played. Generation is the first half of its
  // progress, the playback the second.
  struct OscPlayback {
    std::shared_ptr<generate::OscSender> sender;  // none: no playback
    JobProgress generating(const JobProgress& progress) const;
    void play(const Clip& clip, double fps, const JobProgress& progress) const;
  };
  static OscPlayback read_osc(const nlohmann::json& body);
  using StudioHandler = Response (Studio::*)(const Request&, const Captures&);

  Response route(const Request& request) const;
  void add_routes();

  // The route table's handlers, by the file that holds them.
  Response static_file(const Request& request, const Captures& captures);       // paths.cpp
  Response get_status(const Request& request, const Captures& captures);        // views.cpp
  Response get_files(const Request& request, const Captures& captures);
  Response get_clip(const Request& request, const Captures& captures);
  Response post_generate(const Request& request, const Captures& captures);     // generation.cpp
  Response get_jobs(const Request& request, const Captures& captures);          // studio.cpp
  Response get_job(const Request& request, const Captures& captures);
  Response cancel_job(const Request& request, const Captures& captures);
  Response get_sessions(const Request& request, const Captures& captures);      // sessions.cpp
  Response create_session(const Request& request, const Captures& captures);
  Response get_session(const Request& request, const Captures& captures);
  Response choose(const Request& request, const Captures& captures);
  Response add_phrase(const Request& request, const Captures& captures);
  Response continue_session(const Request& request, const Captures& captures);
  Response render_session(const Request& request, const Captures& captures);
  Response export_session(const Request& request, const Captures& captures);    // exports.cpp

  nlohmann::json status() const;
  nlohmann::json files() const;
  nlohmann::json sessions() const;
  nlohmann::json session_view(const std::string& name) const;
  std::filesystem::path session_dir(const std::string& name) const;
  Response export_video(const std::string& name, const std::filesystem::path& dir);
  static std::string video_name(const std::string& name);
  render::Scene video_scene(const std::string& name, const std::filesystem::path& dir) const;
  void render_video(const render::Scene& scene, const std::string& name, const std::filesystem::path& dir,
                    const JobProgress& progress) const;

  // A partner model's generation (partners.cpp): prime for a solo model, leader for a partner.
  void check_generation_kind(const nlohmann::json& body) const;
  Clip read_leader(const Prime& prime) const;
  Clip read_partner_start(const nlohmann::json& body, const Clip& leader) const;
  Response generate_partners(const nlohmann::json& body, const generate::Settings& settings, const OscPlayback& osc);
  Response export_partner(const Request& request);  // exports.cpp

  Prime read_prime_spec(const nlohmann::json& spec, bool file_only, const char* name = "prime") const;
  Clip read_prime_clip(const Prime& prime) const;
  const model::Model& need_model() const;
  generate::Settings read_settings(const nlohmann::json& body) const;

  // A session being changed: a second change of it is refused (409) meanwhile.
  class SessionLock;
  std::shared_ptr<SessionLock> lock_session(const std::string& name);

  StudioConfig config_;
  std::vector<DataFolder> folders_;
  std::filesystem::path sessions_;
  std::optional<model::Model> model_;
  std::mutex busy_mutex_;
  std::set<std::string> busy_sessions_;
  RouteTable api_routes_;    // paths under /api/
  RouteTable asset_routes_;  // every other path: the front end
  std::unique_ptr<Jobs> jobs_;  // last: its worker stops before the rest goes
};

}  // namespace chor::serve
