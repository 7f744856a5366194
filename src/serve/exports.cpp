// A session's piece as files the choreographer takes away: BVH (in the unit
// asked, else the unit of the artist's first phrase) and MP4 (drawn as chor
// render draws it). Each is kept in the session's export/ folder too.
#include "serve/exports.hpp"

#include <algorithm>

#include <fmt/format.h>

#include "common/atomic_file.hpp"
#include "generate/session.hpp"
#include "motion/bvh.hpp"
#include "render/render.hpp"
#include "render/scene.hpp"
#include "serve/fields.hpp"
#include "serve/generation.hpp"
#include "serve/sessions.hpp"
#include "serve/views.hpp"

namespace chor::serve {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// The unit the session's phrases were read in: what the artist's tools write.
std::string session_units(const generate::Session& s) {
  for (const generate::Part& p : s.parts)
    if (p.phrase) return p.phrase->units;
  return generate::PhraseSource{}.units;
}

std::string video_name(const std::string& name) { return fmt::format("{}.mp4", name); }

void render_video(const render::Scene& scene, const std::string& name, const fs::path& dir,
                  const JobProgress& progress) {
  fs::create_directories(dir / "export");
  render::render_scene(scene, dir / "export" / video_name(name), {}, [&](std::size_t t, std::size_t frames) {
    if (progress) progress(static_cast<long>(t + 1), static_cast<long>(frames));
  });
}

}  // namespace

void ExportHandlers::add_routes(RouteTable& table) {
  table.add("POST", "/api/sessions/{name}/render", member_handler(*this, &ExportHandlers::render_session));
  table.add("GET", "/api/export", member_handler(*this, &ExportHandlers::export_session));
}

// The session's MP4, as a job; /api/export?format=mp4 downloads it.
Response ExportHandlers::render_session(const Request& r, const Captures& c) {
  const std::string name = c.at("name");
  const fs::path dir = session_dir(sessions_, name);
  (void)parse_body(r.body);
  const render::Scene scene = video_scene(name, dir);  // refuse now what would fail in the job
  return submitted(jobs_.submit("render", [name, dir, scene](const JobProgress& progress) {
    render_video(scene, name, dir, progress);
    return json{{"file", video_name(name)}, {"download", fmt::format("/api/export?session={}&format=mp4", name)}};
  }));
}


// ?session=NAME [&format=bvh|mp4] [&output=piece|human|model] [&units=U (BVH)],
// or ?job=ID [&dancer=leader|partnerK] [&units=U]: a partner job's dancer.
Response ExportHandlers::export_session(const Request& r, const Captures&) {
  if (r.query.count("job")) return export_partner(r);
  const std::string name = query_string(r.query, "session");
  const fs::path dir = session_dir(sessions_, name);
  const std::string format = query_or(r.query, "format", "bvh");
  if (format == "mp4") return export_video(name, dir);
  if (format != "bvh") throw HttpError(400, fmt::format("format: '{}' is not bvh or mp4", format.substr(0, 20)));
  const generate::Session s = generate::load_session(dir);
  const std::string units = checked_units(query_or(r.query, "units", session_units(s)));
  const std::vector<generate::ExportedClip> exported = generate::export_piece(s);
  const std::string output = query_or(r.query, "output", exported.front().clip.name);
  const auto it = std::find_if(exported.begin(), exported.end(), [&](const auto& e) { return e.clip.name == output; });
  if (it == exported.end()) throw HttpError(404, fmt::format("output: session {} has no '{}'", name, output.substr(0, 20)));
  // Kept in the session folder too, so the choreographer finds it there.
  const std::string bytes = format_bvh(clip_to_bvh(it->clip, {.metres_per_unit = metres_per_unit(units)}));
  const std::string file = fmt::format("{}-{}.bvh", name, it->clip.name);
  fs::create_directories(dir / "export");
  write_file_atomic(dir / "export" / file, bytes);
  return {200, "application/octet-stream", bytes, file, ""};
}

// One dancer of a finished partner job (partners.cpp) as BVH: the frames the
// page shows, in the unit asked, else the unit the leader was read in.
Response ExportHandlers::export_partner(const Request& r) const {
  if (r.query.count("session")) throw HttpError(400, "job: give session or job, not both");
  const long id = query_long(r.query, "job", 0, 1, 1L << 40);
  const std::optional<json> job = jobs_.status(id);
  if (!job) throw HttpError(404, fmt::format("job {}: no such job (finished jobs are kept a while only)", id));
  if (job->at("state") != "done") throw HttpError(409, fmt::format("job {}: not done", id));
  const json& result = job->at("result");
  if (result.value("kind", "") != "partner") throw HttpError(400, fmt::format("job: {} is not a partner job", id));
  const std::string dancer = query_or(r.query, "dancer", "partner1");
  const json& partners = result.at("partners");
  const json* view = dancer == "leader" ? &result.at("leader") : nullptr;
  const long k = static_cast<long>(partners.size());
  if (!view && dancer.starts_with("partner"))
    view = &partners.at(whole_number("dancer", std::string_view(dancer).substr(7), 1, k) - 1);
  if (!view) throw HttpError(400, fmt::format("dancer: '{}' is not leader or partner1-{}", dancer.substr(0, 20), k));
  const Clip clip = clip_of_view(*view, need_model(model_).skeleton);
  const std::string units = checked_units(query_or(r.query, "units", result.value("units", "cm")));
  const std::string bytes = format_bvh(clip_to_bvh(clip, {.metres_per_unit = metres_per_unit(units)}));
  return {200, "application/octet-stream", bytes, fmt::format("{}.bvh", clip.name), ""};
}

// The whole session as chor render draws it: the artist's parts in one
// colour, the model's in another.
render::Scene ExportHandlers::video_scene(const std::string& name, const fs::path& dir) const {
  std::vector<std::string> notes;
  render::Scene scene = render::load_scene({{dir, {}}}, {}, notes);
  if (scene.frames() > limits_.max_video_frames)
    throw HttpError(400, fmt::format("session {}: {} frames is too long to render here (at most {}); use chor render",
                                     name, scene.frames(), limits_.max_video_frames));
  return scene;
}

// dir/export/NAME.mp4: the one a render job made, unless the session changed
// since (or there is none yet: then it is rendered now, on this request).
Response ExportHandlers::export_video(const std::string& name, const fs::path& dir) const {
  const fs::path file = dir / "export" / video_name(name);
  std::error_code ec;
  const bool current = fs::exists(file, ec) && fs::last_write_time(file, ec) >= fs::last_write_time(dir / "session.json", ec);
  if (!current) render_video(video_scene(name, dir), name, dir, {});
  return {200, "video/mp4", read_file(file), video_name(name), ""};
}

}  // namespace chor::serve
