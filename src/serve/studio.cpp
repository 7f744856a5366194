#include "serve/studio.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <exception>
#include <regex>
#include <system_error>
#include <utility>

#include <fmt/format.h>

#include "common/atomic_file.hpp"
#include "common/errors.hpp"
#include "generate/session.hpp"
#include "motion/bvh.hpp"
#include "motion/clip_store.hpp"
#include "motion/corpus.hpp"
#include "motion/import.hpp"
#include "render/render.hpp"
#include "render/scene.hpp"

namespace chor::serve {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

Response json_response(const json& body, int status = 200) {
  // Names from the data folders need not be UTF-8: shown with U+FFFD, never a throw.
  return {status, "application/json", body.dump(-1, ' ', false, json::error_handler_t::replace), ""};
}

Response error_response(int status, const std::string& message) {
  return json_response({{"error", valid_utf8(message)}}, status);
}

// ------------------------------------------------------------------ paths

bool inside(const fs::path& path, const fs::path& root) {
  auto p = path.begin();
  for (auto r = root.begin(); r != root.end(); ++r, ++p)
    if (p == path.end() || *p != *r) return false;
  return true;
}

// Canonical `path` (which must exist) if it lies inside `root` (canonical), else none.
std::optional<fs::path> canonical_inside(const fs::path& path, const fs::path& root) {
  std::error_code ec;
  const fs::path real = fs::canonical(path, ec);
  if (ec || !inside(real, root)) return std::nullopt;
  return real;
}

// ---------------------------------------------------------------- numbers

long query_long(const Request& r, const std::string& key, long fallback, long lo, long hi) {
  const auto it = r.query.find(key);
  if (it == r.query.end() || it->second.empty()) return fallback;
  long v = 0;
  const std::string& s = it->second;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || end != s.data() + s.size())
    throw HttpError(400, fmt::format("{}: '{}' is not a whole number", key, s.substr(0, 40)));
  if (v < lo || v > hi) throw HttpError(400, fmt::format("{}: {} is not between {} and {}", key, v, lo, hi));
  return v;
}

std::string query_string(const Request& r, const std::string& key) {
  const auto it = r.query.find(key);
  if (it == r.query.end() || it->second.empty()) throw HttpError(400, fmt::format("{}: missing", key));
  return it->second;
}

const json* field(const json& j, const char* key) {
  if (!j.is_object()) throw HttpError(400, "the body must be a JSON object");
  const auto it = j.find(key);
  return it == j.end() || it->is_null() ? nullptr : &*it;
}

long int_field(const json& j, const char* key, std::optional<long> fallback, long lo, long hi) {
  const json* v = field(j, key);
  if (!v) {
    if (!fallback) throw HttpError(400, fmt::format("{}: missing", key));
    return *fallback;
  }
  if (!v->is_number_integer() && !v->is_number_unsigned())
    throw HttpError(400, fmt::format("{}: {} is not a whole number", key, v->dump().substr(0, 40)));
  if (v->is_number_unsigned() && v->get<std::uint64_t>() > static_cast<std::uint64_t>(hi))
    throw HttpError(400, fmt::format("{}: {} is not between {} and {}", key, v->dump(), lo, hi));
  const long x = v->get<long>();
  if (x < lo || x > hi) throw HttpError(400, fmt::format("{}: {} is not between {} and {}", key, x, lo, hi));
  return x;
}

double number_field(const json& j, const char* key, double fallback, double lo, double hi) {
  const json* v = field(j, key);
  if (!v) return fallback;
  if (!v->is_number()) throw HttpError(400, fmt::format("{}: {} is not a number", key, v->dump().substr(0, 40)));
  const double x = v->get<double>();
  if (!(x >= lo && x <= hi)) throw HttpError(400, fmt::format("{}: {} is not between {:g} and {:g}", key, x, lo, hi));
  return x;
}

bool bool_field(const json& j, const char* key, bool fallback) {
  const json* v = field(j, key);
  if (!v) return fallback;
  if (!v->is_boolean()) throw HttpError(400, fmt::format("{}: {} is not true or false", key, v->dump().substr(0, 40)));
  return v->get<bool>();
}

std::string string_field(const json& j, const char* key) {
  const json* v = field(j, key);
  if (!v || !v->is_string() || v->get<std::string>().empty())
    throw HttpError(400, fmt::format("{}: missing (a string)", key));
  return v->get<std::string>();
}

json parse_body(const Request& r) {
  if (r.body.empty()) return json::object();
  try {
    json j = json::parse(r.body);
    if (!j.is_object()) throw HttpError(400, "the body must be a JSON object");
    return j;
  } catch (const json::parse_error& e) {
    throw HttpError(400, fmt::format("the body is not valid JSON: {}", e.what()));
  }
}

// -------------------------------------------------------------- the views

// Positions to 0.1 mm: a twentieth of the size of the full-precision text.
json positions_json(const std::vector<float>& positions) {
  json out = json::array();
  for (float v : positions) out.push_back(std::round(static_cast<double>(v) * 1e4) / 1e4);
  return out;
}

json skeleton_view(const Skeleton& s) {
  return {{"joints", s.names}, {"parents", s.parents}};
}

json clip_view(const Clip& c) {
  return {{"name", c.name},
          {"fps", c.fps},
          {"frames", c.frames()},
          {"skeleton", skeleton_view(c.skeleton)},
          {"positions", positions_json(c.positions)}};
}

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

std::string content_type(const fs::path& file) {
  static const std::map<std::string, std::string> types = {
      {".html", "text/html; charset=utf-8"}, {".js", "text/javascript; charset=utf-8"},
      {".css", "text/css; charset=utf-8"},   {".json", "application/json"},
      {".svg", "image/svg+xml"},             {".png", "image/png"},
      {".map", "application/json"},          {".ico", "image/x-icon"}};
  const auto it = types.find(file.extension().string());
  return it == types.end() ? "application/octet-stream" : it->second;
}

std::string file_kind(const fs::path& p) {
  const std::string name = p.filename().string(), ext = p.extension().string();
  if (name == "corpus.json") return "corpus";
  if (ext == ".bvh" || ext == ".BVH") return "bvh";
  if (ext == ".csv") return "csv";
  if (ext == ".json") {
    // A chor clip says so in its first bytes; anything else (configs, manifests) is left out.
    std::error_code ec;
    if (fs::file_size(p, ec) > (1u << 20) || ec) return "";
    try {
      const json j = read_json_file(p);
      if (j.is_object() && j.value("format", "") == "chor.clip") return "clip";
    } catch (const std::exception&) {
    }
  }
  return "";
}

}  // namespace

std::vector<std::string> checked_relative_path(const std::string& text, const std::string& what, std::size_t max_length) {
  if (text.empty()) throw HttpError(400, fmt::format("{}: empty", what));
  if (text.size() > max_length) throw HttpError(400, fmt::format("{}: longer than {} characters", what, max_length));
  if (text.front() == '/') throw HttpError(400, fmt::format("{}: '{}' is absolute; give a path inside a data folder", what, text));
  for (char c : text)
    if (static_cast<unsigned char>(c) < 0x20 || c == '\\' || c == 0x7f)
      throw HttpError(400, fmt::format("{}: holds a control character or a backslash", what));
  std::vector<std::string> parts;
  std::size_t start = 0;
  for (;;) {
    const std::size_t slash = text.find('/', start);
    std::string part = text.substr(start, slash == std::string::npos ? std::string::npos : slash - start);
    if (part.empty() || part == "." || part == "..")
      throw HttpError(400, fmt::format("{}: '{}' has an empty, '.' or '..' component", what, text));
    parts.push_back(std::move(part));
    if (slash == std::string::npos) break;
    start = slash + 1;
  }
  return parts;
}

// ------------------------------------------------------------- the studio

class Studio::SessionLock {
 public:
  SessionLock(Studio& s, std::string name) : studio_(s), name_(std::move(name)) {}
  ~SessionLock() {
    std::lock_guard lock(studio_.busy_mutex_);
    studio_.busy_sessions_.erase(name_);
  }

 private:
  Studio& studio_;
  std::string name_;
};

std::shared_ptr<Studio::SessionLock> Studio::lock_session(const std::string& name) {
  std::lock_guard lock(busy_mutex_);
  if (!busy_sessions_.insert(name).second)
    throw HttpError(409, fmt::format("session {} is busy (a generation or change is running); try again when it is done", name));
  return std::make_shared<SessionLock>(*this, name);
}

struct Studio::Prime {
  fs::path file;
  std::optional<std::size_t> corpus_clip;  // a corpus's clip, by index
  generate::FrameRange range;
  std::vector<std::string> fps_in;
};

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
  if (!config_.model.empty()) model_ = generate::load_run(config_.model, config_.checkpoint);
  jobs_ = std::make_unique<Jobs>();
}

Studio::~Studio() { jobs_->shutdown(); }

std::vector<std::string> Studio::data_labels() const {
  std::vector<std::string> labels;
  for (const auto& f : folders_) labels.push_back(f.label);
  return labels;
}

fs::path Studio::resolve(const std::string& client_path) const {
  const std::vector<std::string> parts = checked_relative_path(client_path, "path", config_.limits.max_path);
  const auto folder = std::find_if(folders_.begin(), folders_.end(), [&](const auto& f) { return f.label == parts[0]; });
  if (folder == folders_.end())
    throw HttpError(404, fmt::format("path: '{}' is not in a data folder (they are: {})", client_path,
                                     fmt::join(data_labels(), ", ")));
  fs::path full = folder->root;
  for (std::size_t i = 1; i < parts.size(); ++i) full /= parts[i];
  std::error_code ec;
  if (!fs::exists(full, ec)) throw HttpError(404, fmt::format("path: {} does not exist", client_path));
  const auto real = canonical_inside(full, folder->root);
  if (!real) throw HttpError(400, fmt::format("path: {} leads outside the data folder {}", client_path, parts[0]));
  return *real;
}

Response Studio::handle(const Request& request) {
  try {
    if (request.body.size() > config_.limits.max_body)
      return error_response(413, fmt::format("the body is over {} bytes", config_.limits.max_body));
    return route(request);
  } catch (const HttpError& e) {
    return error_response(e.status(), e.what());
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

Response Studio::route(const Request& r) {
  const std::string& p = r.path;
  const bool get = r.method == "GET", post = r.method == "POST";
  if (p.empty() || p[0] != '/') throw HttpError(400, "path: must start with /");
  if (p.rfind("/api/", 0) != 0) {
    if (!get) throw HttpError(405, fmt::format("{} {}: only GET is served here", r.method, p));
    return static_file(p);
  }
  if (get && p == "/api/status") return json_response(status());
  if (get && p == "/api/files") return json_response(files());
  if (get && p == "/api/clip") return json_response(clip(r));
  if (post && p == "/api/generate") return generate(parse_body(r));
  if (get && p == "/api/jobs") return json_response({{"jobs", jobs_->list()}});
  if (p.rfind("/api/jobs/", 0) == 0 && (get || r.method == "DELETE")) {
    Request q;
    q.query["id"] = p.substr(10);
    const long id = query_long(q, "id", 0, 1, 1L << 40);
    if (get) {
      auto s = jobs_->status(id);
      if (!s) throw HttpError(404, fmt::format("job {}: no such job (finished jobs are kept a while only)", id));
      return json_response(*s);
    }
    if (!jobs_->cancel(id)) throw HttpError(404, fmt::format("job {}: not queued or running", id));
    return json_response(*jobs_->status(id, false));
  }
  if (get && p == "/api/sessions") return json_response(sessions());
  if (post && p == "/api/sessions") return create_session(parse_body(r));
  if (p.rfind("/api/sessions/", 0) == 0) {
    const std::string rest = p.substr(14);
    const std::size_t slash = rest.find('/');
    const std::string name = check_session_name(rest.substr(0, slash));
    const std::string action = slash == std::string::npos ? "" : rest.substr(slash + 1);
    if ((get && action.empty()) || (post && !action.empty())) return session_action(name, action, r);
  }
  if (get && p == "/api/export") return export_session(r);
  throw HttpError(404, fmt::format("{} {}: no such endpoint", r.method, p));
}

Response Studio::static_file(const std::string& url_path) const {
  std::string rel = url_path == "/" ? "index.html" : url_path.substr(1);
  fs::path root = config_.assets;
  const std::vector<std::string> parts = checked_relative_path(rel, "path", config_.limits.max_path);
  if (parts[0] == "node_modules") throw HttpError(404, fmt::format("{}: not served", url_path));
  if (parts[0] == "three") {  // the import map's "three" and "three/addons/"
    const bool allowed = parts.size() > 2 && (parts[1] == "build" || (parts[1] == "examples" && parts[2] == "jsm"));
    if (!allowed) throw HttpError(404, fmt::format("{}: not served", url_path));
    root = root / "node_modules" / "three";
  }
  fs::path full = root;
  for (std::size_t i = parts[0] == "three" ? 1 : 0; i < parts.size(); ++i) full /= parts[i];
  std::error_code ec;
  const fs::path real_root = fs::canonical(root, ec);
  if (ec || !fs::is_regular_file(full, ec)) throw HttpError(404, fmt::format("{}: not found", url_path));
  const auto real = canonical_inside(full, real_root);
  if (!real) throw HttpError(404, fmt::format("{}: not found", url_path));
  return {200, content_type(*real), read_file(*real), ""};
}

json Studio::status() const {
  json model = nullptr;
  if (model_)
    model = {{"run", model_->run.string()},
             {"checkpoint", model_->checkpoint},
             {"step", model_->network.step},
             {"fps", model_->fps},
             {"skeleton", model_->skeleton_name},
             {"joints", model_->skeleton.size()}};
  const Limits& l = config_.limits;
  return {{"model", model},
          {"data", data_labels()},
          {"sessions_folder", folders_.front().label + "/sessions"},
          {"limits",
           {{"max_frames", l.max_frames}, {"max_variations", l.max_variations}, {"max_body", l.max_body}}}};
}

json Studio::files() const {
  json list = json::array();
  bool truncated = false;
  for (const DataFolder& f : folders_) {
    std::error_code ec;
    fs::recursive_directory_iterator it(f.root, fs::directory_options::skip_permission_denied, ec), end;
    for (; !ec && it != end; it.increment(ec)) {
      const fs::path& p = it->path();
      const std::string name = p.filename().string();
      if (it->is_directory(ec)) {
        // Hidden folders, installed packages and sessions' own parts stay out of the list.
        if (name.front() == '.' || name == "node_modules" || it.depth() > 8 || fs::exists(p / "session.json", ec))
          it.disable_recursion_pending();
        continue;
      }
      const std::string kind = file_kind(p);
      if (kind.empty() || !canonical_inside(p, f.root)) continue;
      if (list.size() >= config_.limits.max_listed) {
        truncated = true;
        break;
      }
      json entry = {{"path", f.label + "/" + p.lexically_relative(f.root).generic_string()}, {"kind", kind}};
      if (kind == "corpus") {
        try {  // its clips, by index: the names and lengths corpus.json lists
          const json c = read_json_file(p);
          json clips = json::array();
          for (const json& e : c.at("clips"))
            clips.push_back({{"name", e.value("name", "")}, {"frames", e.value("frames", 0)}, {"split", e.value("split", "")}});
          entry["clips"] = clips;
          entry["fps"] = c.value("fps", 0.0);
        } catch (const std::exception&) {
          continue;
        }
      }
      list.push_back(entry);
    }
    if (truncated) break;
  }
  std::sort(list.begin(), list.end(), [](const json& a, const json& b) { return a["path"] < b["path"]; });
  return {{"files", list}, {"truncated", truncated}, {"sessions", sessions()["sessions"]}};
}

// ------------------------------------------------------------- clips, primes

Studio::Prime Studio::read_prime_spec(const json& spec, bool file_only) const {
  if (!spec.is_object()) throw HttpError(400, "prime: must be an object {path, begin, end}");
  Prime p;
  p.file = resolve(string_field(spec, "path"));
  if (fs::is_directory(p.file)) p.file /= "corpus.json";
  if (field(spec, "clip") || p.file.filename() == "corpus.json") {
    if (file_only) throw HttpError(400, "prime: a session's phrase must be a file (BVH, CSV or clip), not a corpus's clip");
    p.corpus_clip = static_cast<std::size_t>(int_field(spec, "clip", 0, 0, 1000000));
  }
  const long max = static_cast<long>(config_.limits.max_clip_frames);
  p.range.begin = static_cast<std::size_t>(int_field(spec, "begin", 0, 0, max));
  if (field(spec, "end")) p.range.end = static_cast<std::size_t>(int_field(spec, "end", {}, 1, max));
  if (p.range.end && *p.range.end <= p.range.begin)
    throw HttpError(400, fmt::format("prime: end {} must be after begin {}", *p.range.end, p.range.begin));
  if (field(spec, "fps")) p.fps_in.push_back(fmt::format("{}", int_field(spec, "fps", {}, 1, 1000)));
  return p;
}

namespace {

// A recording as the viewer shows it: its own skeleton and frames (a corpus's
// clip: as the corpus holds it).
Clip read_viewed(const fs::path& file, std::optional<std::size_t> corpus_clip, const ImportOptions& options,
                 std::size_t max_frames) {
  Clip clip;
  if (corpus_clip) {
    Corpus corpus = load_corpus(file);
    if (*corpus_clip >= corpus.clips.size())
      throw HttpError(404, fmt::format("clip: {} is not below the corpus's {} clips", *corpus_clip, corpus.clips.size()));
    clip = std::move(corpus.clips[*corpus_clip].clip);
  } else {
    if (file_kind(file).empty() || file_kind(file) == "corpus")
      throw HttpError(400, fmt::format("path: {} is not a BVH, Kinect CSV or chor clip", file.filename().string()));
    clip = read_motion_file(file, options);
  }
  if (clip.frames() > max_frames)
    throw HttpError(400, fmt::format("{}: {} frames is more than the viewer opens ({})", file.filename().string(),
                                     clip.frames(), max_frames));
  return clip;
}

}  // namespace

Clip Studio::read_prime_clip(const Prime& p) const {
  const generate::Model& model = need_model();
  const ImportOptions options = generate::import_options({p.file, p.range, p.fps_in, "cm", {}});
  if (!p.corpus_clip) return generate::read_prime(model, p.file, p.range, options);
  const Clip clip = read_viewed(p.file, p.corpus_clip, options, config_.limits.max_clip_frames);
  const std::size_t end = p.range.end.value_or(clip.frames());
  if (p.range.begin >= end || end > clip.frames())
    throw HttpError(400, fmt::format("prime: frames {}-{} are not within the clip's {} frames", p.range.begin, end,
                                     clip.frames()));
  return generate::conform_prime(model, slice_frames(clip, p.range.begin, end), options);
}

json Studio::clip(const Request& r) const {
  const fs::path file = resolve(query_string(r, "path"));
  const fs::path target = fs::is_directory(file) ? file / "corpus.json" : file;
  std::optional<std::size_t> index;
  if (r.query.count("clip") || target.filename() == "corpus.json")
    index = static_cast<std::size_t>(query_long(r, "clip", 0, 0, 1000000));
  ImportOptions options;
  if (r.query.count("fps")) options.fps_in.push_back({"", static_cast<double>(query_long(r, "fps", 0, 1, 1000))});
  json view = clip_view(read_viewed(target, index, options, config_.limits.max_clip_frames));
  view["path"] = r.query.at("path");
  return view;
}

const generate::Model& Studio::need_model() const {
  if (!model_) throw HttpError(409, "the studio was started without a model (chor studio --model RUN)");
  return *model_;
}

generate::Settings Studio::read_settings(const json& body) const {
  const Limits& l = config_.limits;
  generate::Settings s;
  s.frames = int_field(body, "frames", 150, 1, l.max_frames);
  s.variations = static_cast<int>(int_field(body, "variations", 3, 1, l.max_variations));
  s.seed = static_cast<std::uint64_t>(int_field(body, "seed", 1, 0, 1L << 53));
  s.sampling.temperature = number_field(body, "temperature", 1, 0.01, 10);
  s.sampling.sigma_scale = number_field(body, "sigma_scale", 1, 0, 10);
  s.sampling.most_likely = bool_field(body, "most_likely", false);
  s.sampling.noise_frames = number_field(body, "noise_frames", generate::kDefaultNoiseFrames, 0, 1000);
  s.sampling.component_temperature = number_field(body, "component_temperature", 1, 0.05, 20);
  const generate::SigmaSchedule breathing = generate::default_sigma_schedule();
  s.sampling.sigma_schedule = breathing.keys;
  s.sampling.sigma_repeat = breathing.repeat;
  if (const json* schedule = field(body, "sigma_schedule"); schedule && !schedule->is_null()) {
    if (!schedule->is_string())
      throw HttpError(400, fmt::format("sigma_schedule: {} is not a string like \"0:1,60:1.1\"",
                                       schedule->dump().substr(0, 40)));
    const generate::SigmaSchedule asked = generate::parse_sigma_schedule(schedule->get<std::string>(), "sigma_schedule");
    s.sampling.sigma_schedule = asked.keys;
    s.sampling.sigma_repeat = asked.repeat;
  }
  s.rigid = bool_field(body, "rigid", generate::kDefaultRigid);
  s.validate();
  return s;
}

Response Studio::generate(const json& body) {
  need_model();
  const generate::Settings settings = read_settings(body);
  const json* spec = field(body, "prime");
  if (!spec) throw HttpError(400, "prime: missing ({path, begin, end})");
  const Prime prime = read_prime_spec(*spec, false);
  Clip prime_clip = read_prime_clip(prime);  // here, so that a bad prime is a 400 now, not a failed job
  const auto id = jobs_->submit("generate", [this, settings, prime = std::move(prime_clip)](const JobProgress& progress) {
    const std::vector<Clip> clips = generate::continuations(*model_, prime, settings, progress);
    json variations = json::array();
    for (std::size_t k = 0; k < clips.size(); ++k) {
      json v = clip_view(clips[k]);
      v["sampler_seed"] = generate::variation_seed(settings.seed, static_cast<int>(k));
      variations.push_back(std::move(v));
    }
    return json{{"prime", clip_view(prime)},
                {"variations", variations},
                {"frames", settings.frames},
                {"seed", settings.seed},
                {"sampling", generate::sampling_to_json(settings.sampling)}};
  });
  if (!id) throw HttpError(503, "the studio is busy with other generations; try again when one is done");
  return json_response({{"job", *id}}, 202);
}

// ------------------------------------------------------------------ sessions

fs::path Studio::session_dir(const std::string& name) const {
  const fs::path dir = sessions_ / check_session_name(name);
  if (!fs::exists(dir / "session.json")) throw HttpError(404, fmt::format("session {}: no such session", name));
  if (!canonical_inside(dir, sessions_)) throw HttpError(400, fmt::format("session {}: leads outside the sessions folder", name));
  return dir;
}

json Studio::sessions() const {
  json list = json::array();
  std::error_code ec;
  for (fs::directory_iterator it(sessions_, ec), end; !ec && it != end; it.increment(ec)) {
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

json Studio::session_view(const std::string& name) const {
  const generate::Session s = generate::load_session(session_dir(name));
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

namespace {

generate::PhraseSource phrase_source(const fs::path& file, const generate::FrameRange& range,
                                     const std::vector<std::string>& fps_in) {
  return {file, range, fps_in, "cm", {}};
}

}  // namespace

Response Studio::create_session(const json& body) {
  const generate::Model& model = need_model();
  const std::string name = check_session_name(string_field(body, "name"));
  const generate::SessionMode mode = generate::parse_session_mode(string_field(body, "mode"));
  const json* spec = field(body, "phrase");
  if (!spec) throw HttpError(400, "phrase: missing ({path, begin, end}: the artist's first phrase)");
  const Prime p = read_prime_spec(*spec, true);
  const auto lock = lock_session(name);
  const fs::path dir = sessions_ / name;
  if (fs::exists(dir / "session.json")) throw HttpError(409, fmt::format("session {} exists; pick another name", name));
  generate::create_session(dir, model, mode, phrase_source(p.file, p.range, p.fps_in));
  return json_response(session_view(name), 201);
}

Response Studio::session_action(const std::string& name, const std::string& action, const Request& r) {
  if (action.empty()) return json_response(session_view(name));
  const fs::path dir = session_dir(name);
  const json body = parse_body(r);
  if (action == "choose") {
    const std::string part = string_field(body, "part");
    const int variation = static_cast<int>(int_field(body, "variation", {}, 1, 1024));
    const auto lock = lock_session(name);
    generate::Session s = generate::load_session(dir);
    generate::choose(s, part, variation);
    return json_response(session_view(name));
  }
  if (action == "add") {
    const json* spec = field(body, "phrase");
    if (!spec) throw HttpError(400, "phrase: missing ({path, begin, end})");
    const Prime p = read_prime_spec(*spec, true);
    const auto lock = lock_session(name);
    generate::Session s = generate::load_session(dir);
    generate::add_human(s, need_model(), phrase_source(p.file, p.range, p.fps_in));
    return json_response(session_view(name));
  }
  if (action == "continue") {
    const generate::Settings settings = read_settings(body);
    need_model();
    auto lock = lock_session(name);
    {
      const generate::Session s = generate::load_session(dir);  // refuse now what would fail in the job
      if (s.next_is_human())
        throw HttpError(409, fmt::format("session {}: the artist's {} comes next (add a phrase), not the model's", name,
                                         s.next_id()));
    }
    const auto id = jobs_->submit("continue", [this, name, dir, settings, lock](const JobProgress& progress) {
      generate::Session s = generate::load_session(dir);
      generate::continue_model(s, *model_, settings, progress);
      return session_view(name);
    });
    if (!id) throw HttpError(503, "the studio is busy with other generations; try again when one is done");
    return json_response({{"job", *id}}, 202);
  }
  if (action == "render") {
    const render::Scene scene = video_scene(name, dir);  // refuse now what would fail in the job
    const auto id = jobs_->submit("render", [this, name, dir, scene](const JobProgress& progress) {
      render_video(scene, name, dir, progress);
      return json{{"file", video_name(name)},
                  {"download", fmt::format("/api/export?session={}&format=mp4", name)}};
    });
    if (!id) throw HttpError(503, "the studio is busy with other jobs; try again when one is done");
    return json_response({{"job", *id}}, 202);
  }
  throw HttpError(404,
                  fmt::format("POST /api/sessions/{}/{}: no such action (continue, choose, add, render)", name, action));
}

Response Studio::export_session(const Request& r) {
  const std::string name = query_string(r, "session");
  const fs::path dir = session_dir(name);
  const std::string format = r.query.count("format") ? r.query.at("format") : "bvh";
  if (format == "mp4") return export_video(name, dir);
  if (format != "bvh") throw HttpError(400, fmt::format("format: '{}' is not bvh or mp4", format.substr(0, 20)));
  const generate::Session s = generate::load_session(dir);
  const std::vector<generate::ExportedClip> exported = generate::export_piece(s);
  const std::string output = r.query.count("output") ? r.query.at("output") : exported.front().clip.name;
  const auto it = std::find_if(exported.begin(), exported.end(), [&](const auto& e) { return e.clip.name == output; });
  if (it == exported.end()) throw HttpError(404, fmt::format("output: session {} has no '{}'", name, output.substr(0, 20)));
  // Kept in the session folder too, so the choreographer finds it there.
  const std::string bytes = format_bvh(clip_to_bvh(it->clip));
  const std::string file = fmt::format("{}-{}.bvh", name, it->clip.name);
  fs::create_directories(dir / "export");
  write_file_atomic(dir / "export" / file, bytes);
  return {200, "application/octet-stream", bytes, file};
}

// ---------------------------------------------------------------- video export

std::string Studio::video_name(const std::string& name) { return fmt::format("{}.mp4", name); }

// The whole session as chor render draws it: the artist's parts in one
// colour, the model's in another.
render::Scene Studio::video_scene(const std::string& name, const fs::path& dir) const {
  std::vector<std::string> notes;
  render::Scene scene = render::load_scene({{dir, {}}}, {}, notes);
  if (scene.frames() > limits().max_video_frames)
    throw HttpError(400, fmt::format("session {}: {} frames is too long to render here (at most {}); use chor render",
                                     name, scene.frames(), limits().max_video_frames));
  return scene;
}

void Studio::render_video(const render::Scene& scene, const std::string& name, const fs::path& dir,
                          const JobProgress& progress) const {
  fs::create_directories(dir / "export");
  render::render_scene(scene, dir / "export" / video_name(name), {}, [&](std::size_t t, std::size_t frames) {
    if (progress) progress(static_cast<long>(t + 1), static_cast<long>(frames));
  });
}

// dir/export/NAME.mp4: the one a render job made, unless the session changed
// since (or there is none yet: then it is rendered now, on this request).
Response Studio::export_video(const std::string& name, const fs::path& dir) {
  const fs::path file = dir / "export" / video_name(name);
  std::error_code ec;
  const bool current = fs::exists(file, ec) && fs::last_write_time(file, ec) >= fs::last_write_time(dir / "session.json", ec);
  if (!current) render_video(video_scene(name, dir), name, dir, {});
  return {200, "video/mp4", read_file(file), video_name(name)};
}

}  // namespace chor::serve
