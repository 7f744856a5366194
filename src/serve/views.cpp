// The studio's read-only views: its status, the files it can open, and one
// clip as the viewer draws it (views.hpp for the JSON shapes they share).
#include "serve/views.hpp"

#include <cmath>
#include <exception>
#include <system_error>

#include <fmt/format.h>

#include "common/atomic_file.hpp"
#include "motion/clip_store.hpp"
#include "motion/corpus.hpp"
#include "serve/fields.hpp"
#include "serve/sessions.hpp"

namespace chor::serve {

namespace fs = std::filesystem;
using nlohmann::json;

// Positions to 0.1 mm: a twentieth of the size of the full-precision text.
json positions_json(const std::vector<float>& positions) {
  json out = json::array();
  for (float v : positions) out.push_back(std::round(static_cast<double>(v) * 1e4) / 1e4);
  return out;
}

json skeleton_view(const Skeleton& s) { return {{"joints", s.names}, {"parents", s.parents}}; }

json clip_view(const Clip& c) {
  return {{"name", c.name},
          {"fps", c.fps},
          {"frames", c.frames()},
          {"units", "m"},  // a Clip's positions always are (ARCHITECTURE.md, Invariants)
          {"skeleton", skeleton_view(c.skeleton)},
          {"positions", positions_json(c.positions)}};
}

json variations_view(const std::vector<Clip>& clips, std::uint64_t seed) {
  json variations = json::array();
  for (std::size_t k = 0; k < clips.size(); ++k) {
    json v = clip_view(clips[k]);
    v["sampler_seed"] = generate::variation_seed(seed, static_cast<int>(k));
    variations.push_back(std::move(v));
  }
  return variations;
}

Clip clip_of_view(const json& view, const Skeleton& skeleton) {
  Clip c;
  c.name = view.at("name").get<std::string>();
  c.skeleton = skeleton;
  c.fps = view.at("fps").get<double>();
  c.positions = view.at("positions").get<std::vector<float>>();
  c.source.format = "generated";
  c.validate();
  return c;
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

json ViewHandlers::status() const {
  json model = nullptr;
  if (model_)
    model = {{"run", model_->run.string()},
             {"kind", model_->partner ? "partner" : "solo"},  // a partner dances with a leader (issue 16)
             {"checkpoint", model_->checkpoint},
             {"step", model_->network.step},
             {"fps", model_->fps},
             {"skeleton", model_->skeleton_name},
             {"joints", model_->skeleton.size()}};
  if (model_ && model_->partner) model["reach_m"] = model_->partner->reach_m;  // how far its partners stray before drawn back
  const Limits& l = limits_;
  return {{"model", model},
          {"data", data_.labels()},
          {"sessions_folder", data_.sessions_label()},
          {"limits",
           {{"max_frames", l.max_frames}, {"max_variations", l.max_variations}, {"max_body", l.max_body}}}};
}

namespace {

// A corpus's entry in the file list: its clips by index, the names and lengths corpus.json lists.
bool add_corpus_clips(const fs::path& corpus_json, json& entry) {
  try {
    const json c = read_json_file(corpus_json);
    json clips = json::array();
    for (const json& e : c.at("clips"))
      clips.push_back({{"name", e.value("name", "")}, {"frames", e.value("frames", 0)}, {"split", e.value("split", "")}});
    entry["clips"] = clips;
    entry["fps"] = c.value("fps", 0.0);
    return true;
  } catch (const std::exception&) {
    return false;
  }
}

}  // namespace

json ViewHandlers::files() const {
  json list = json::array();
  bool truncated = false;
  for (const DataFolders::Folder& f : data_.folders()) {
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
      if (list.size() >= limits_.max_listed) {
        truncated = true;
        break;
      }
      json entry = {{"path", f.label + "/" + p.lexically_relative(f.root).generic_string()}, {"kind", kind}};
      if (kind == "corpus" && !add_corpus_clips(p, entry)) continue;
      list.push_back(entry);
    }
    if (truncated) break;
  }
  std::sort(list.begin(), list.end(), [](const json& a, const json& b) { return a["path"] < b["path"]; });
  return {{"files", list}, {"truncated", truncated}, {"sessions", list_sessions(data_.sessions())["sessions"]}};
}

void ViewHandlers::add_routes(RouteTable& table) {
  table.add("GET", "/api/status", member_handler(*this, &ViewHandlers::get_status));
  table.add("GET", "/api/files", member_handler(*this, &ViewHandlers::get_files));
  // ?path=LABEL/FILE[&clip=N][&fps=N][&units=U]
  table.add("GET", "/api/clip", member_handler(*this, &ViewHandlers::get_clip));
}

Response ViewHandlers::get_status(const Request&, const Captures&) const { return json_response(status()); }

Response ViewHandlers::get_files(const Request&, const Captures&) const { return json_response(files()); }

// ?path=LABEL/FILE [&clip=N (a corpus's)] [&fps=N (the file's rate)] [&units=U
// (a BVH's length unit; CSVs, clips and corpora hold metres)].
Response ViewHandlers::get_clip(const Request& r, const Captures&) const {
  const fs::path file = data_.resolve(query_string(r.query, "path"));
  const fs::path target = fs::is_directory(file) ? file / "corpus.json" : file;
  std::optional<std::size_t> index;
  if (r.query.count("clip") || target.filename() == "corpus.json")
    index = static_cast<std::size_t>(query_long(r.query, "clip", 0, 0, 1000000));
  ImportOptions options = generate::import_options(
      {{}, {}, {}, checked_units(query_or(r.query, "units", generate::PhraseSource{}.units)), {}});
  if (r.query.count("fps")) options.fps_in.push_back({"", static_cast<double>(query_long(r.query, "fps", 0, 1, 1000))});
  json view = clip_view(read_viewed(target, index, options, limits_.max_clip_frames));
  view["path"] = r.query.at("path");
  return json_response(view);
}

}  // namespace chor::serve
