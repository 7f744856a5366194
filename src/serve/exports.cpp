// A session's piece as files the choreographer takes away: BVH (in the unit
// asked, else the unit of the artist's first phrase) and MP4 (drawn as chor
// render draws it). Each is kept in the session's export/ folder too.
#include <algorithm>

#include <fmt/format.h>

#include "common/atomic_file.hpp"
#include "generate/session.hpp"
#include "motion/bvh.hpp"
#include "render/render.hpp"
#include "render/scene.hpp"
#include "serve/fields.hpp"
#include "serve/studio.hpp"

namespace chor::serve {

namespace fs = std::filesystem;

namespace {

// The unit the session's phrases were read in: what the artist's tools write.
std::string session_units(const generate::Session& s) {
  for (const generate::Part& p : s.parts)
    if (p.phrase) return p.phrase->units;
  return generate::PhraseSource{}.units;
}

}  // namespace

// ?session=NAME [&format=bvh|mp4] [&output=piece|human|model] [&units=U (BVH)]
Response Studio::export_session(const Request& r, const Captures&) {
  const std::string name = query_string(r.query, "session");
  const fs::path dir = session_dir(name);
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
  return {200, "video/mp4", read_file(file), video_name(name), ""};
}

}  // namespace chor::serve
