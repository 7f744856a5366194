#include "render/scene.hpp"

#include <cmath>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "common/errors.hpp"
#include "common/json_field.hpp"
#include "generate/session.hpp"
#include "motion/clip_store.hpp"
#include "motion/couple_clip.hpp"
#include "motion/resample.hpp"

namespace chor::render {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

struct Segment {
  std::string id;
  std::size_t begin = 0, end = 0;
};

StickFigure uniform_figure(Clip clip, const Color& colour) {
  StickFigure f;
  f.colours.assign(clip.frames(), colour);
  f.clip = std::move(clip);
  return f;
}

// The artist's parts (A*) in one colour, the model's (B*) in the other.
StickFigure part_figure(Clip clip, const std::vector<Segment>& parts, const Color& human, const Color& model) {
  StickFigure f = uniform_figure(std::move(clip), human);
  for (const Segment& s : parts)
    for (std::size_t t = s.begin; t < s.end && t < f.colours.size(); ++t) f.colours[t] = s.id[0] == 'B' ? model : human;
  return f;
}

void cut_figure(StickFigure& f, std::size_t begin, std::size_t end) {
  f.clip = slice_frames(f.clip, begin, end);
  f.colours = std::vector<Color>(f.colours.begin() + static_cast<long>(begin), f.colours.begin() + static_cast<long>(end));
}

// A range given as FILE:START-END, in the input's own frames.
void apply_range(std::vector<StickFigure>& figures, const Input& in) {
  if (in.range.begin == 0 && !in.range.end) return;
  for (StickFigure& f : figures) {
    const std::size_t n = f.clip.frames();
    if (in.range.begin >= n)
      throw ParameterError(fmt::format("{}:{}-: START is past the last frame ({} frames)", in.path.string(),
                                       in.range.begin, n));
    cut_figure(f, in.range.begin, std::min(n, in.range.end.value_or(n)));
  }
}

// To the scene's clock; a frame's colour is that of the nearest source frame.
void conform_rate(StickFigure& f, double fps, std::vector<std::string>& notes) {
  if (std::abs(f.clip.fps - fps) <= 1e-6 * fps) return;
  notes.push_back(fmt::format("{}: resampled from {:g} to {:g} fps", f.clip.name, f.clip.fps, fps));
  const double from = f.clip.fps;
  f.clip = resample(f.clip, fps);
  std::vector<Color> colours;
  for (std::size_t t = 0; t < f.clip.frames(); ++t)
    colours.push_back(f.colours[std::min(f.colours.size() - 1, static_cast<std::size_t>(std::llround(t * from / fps)))]);
  f.colours = std::move(colours);
}

struct Added {
  std::vector<StickFigure> figures;
  std::vector<LegendEntry> legend;
  std::size_t colours_used = 1;
};

// "sess" for sess, sess/ and /abs/sess/.: what the legend calls a session.
std::string folder_name(const fs::path& dir) {
  fs::path p = fs::absolute(dir).lexically_normal();
  if (!p.has_filename()) p = p.parent_path();
  return p.filename().string();
}

std::vector<LegendEntry> part_legend(const std::string& name, const Color& human, const Color& model, bool any_model) {
  std::vector<LegendEntry> legend{{name + ": artist (A)", human}};
  if (any_model) legend.push_back({name + ": model (B)", model});
  return legend;
}

Added from_session(const fs::path& dir, std::size_t colour) {
  const generate::Session session = generate::load_session(dir);
  const Color human = palette(colour), model = palette(colour + 1);
  Added a{{}, {}, 2};
  bool any_model = false;
  for (generate::ExportedClip& e : generate::export_piece(session)) {
    std::vector<Segment> parts;
    for (const auto& s : e.segments) parts.push_back({s.id, s.begin, s.end}), any_model |= s.id[0] == 'B';
    a.figures.push_back(part_figure(std::move(e.clip), parts, human, model));
  }
  a.legend = part_legend(folder_name(dir), human, model, any_model);
  return a;
}

// An export's clip, from the first of its files that chor reads (chor's BVH is in cm at the export's rate).
Clip read_export_clip(const fs::path& dir, const json& files, double fps, const std::string& manifest,
                      const std::string& field) {
  for (const char* ext : {".json", ".bvh", ".csv"})
    for (const json& f : files)
      if (f.is_string() && fs::path(f.get<std::string>()).extension() == ext) {
        ImportOptions o;
        o.fps_in = {{"", fps}};
        o.keep_height = true;  // chor's own output, on the floor its generation danced on
        return read_motion_file(dir / f.get<std::string>(), o);
      }
  throw InputError(manifest, 0, field, "names no clip chor reads (.json, .bvh or .csv)");
}

std::vector<Segment> read_segments(const json& parts, std::size_t frames, const std::string& manifest,
                                   const std::string& field) {
  if (!parts.is_array()) throw InputError(manifest, 0, field, "must be a list of parts");
  std::vector<Segment> segments;
  for (std::size_t k = 0; k < parts.size(); ++k) {
    const std::string at = fmt::format("{}[{}]", field, k);
    const auto id = json_field<std::string>(parts[k], "id", manifest);
    const auto range = json_field<std::vector<std::size_t>>(parts[k], "frames", manifest);
    if (id.empty() || (id[0] != 'A' && id[0] != 'B')) throw InputError(manifest, 0, at + ".id", fmt::format("'{}' is not an A or B part", id));
    if (range.size() != 2 || range[0] > range[1] || range[1] > frames)
      throw InputError(manifest, 0, at + ".frames", fmt::format("must be [BEGIN, END] within the output's {} frames", frames));
    segments.push_back({id, range[0], range[1]});
  }
  return segments;
}

Added from_export(const fs::path& dir, std::size_t colour) {
  const fs::path file = dir / "export.json";
  const std::string manifest = file.string();
  const json j = read_json_file(file);
  if (json_field<std::string>(j, "format", manifest) != "chor.session-export")
    throw InputError(manifest, 0, "format", "is not 'chor.session-export'");
  const double fps = json_field<double>(j, "fps", manifest);
  if (!(fps > 0) || !std::isfinite(fps)) throw InputError(manifest, 0, "fps", "must be a positive number");
  const json outputs = json_field<json>(j, "outputs", manifest);
  if (!outputs.is_array() || outputs.empty()) throw InputError(manifest, 0, "outputs", "must list the exported clips");
  const Color human = palette(colour), model = palette(colour + 1);
  Added a{{}, {}, 2};
  bool any_model = false;
  for (std::size_t i = 0; i < outputs.size(); ++i) {
    const std::string at = fmt::format("outputs[{}]", i);
    Clip clip = read_export_clip(dir, json_field<json>(outputs[i], "files", manifest), fps, manifest, at + ".files");
    if (clip.frames() == 0 || clip.frames() != json_field<std::size_t>(outputs[i], "frames", manifest))
      throw InputError(manifest, 0, at + ".frames", fmt::format("the clip has {} frames", clip.frames()));
    if (is_couple(clip.skeleton)) continue;  // a duet's couple: its leader and partner outputs again
    const auto parts = read_segments(json_field<json>(outputs[i], "parts", manifest), clip.frames(), manifest, at + ".parts");
    for (const Segment& s : parts) any_model |= s.id[0] == 'B';
    a.figures.push_back(part_figure(std::move(clip), parts, human, model));
  }
  a.legend = part_legend(folder_name(dir), human, model, any_model);
  return a;
}

// A file is a figure in its own colour; a couple's clip (motion/couple_clip.hpp) two, one a dancer.
Added from_file(const fs::path& file, const ImportOptions& options, std::size_t colour) {
  Clip clip = read_motion_file(file, options);
  if (clip.frames() == 0) throw InputError(file.string(), 0, "", "holds no frames");
  const std::string name = file.filename().string();
  if (!is_couple(clip.skeleton))
    return {{uniform_figure(std::move(clip), palette(colour))}, {{name, palette(colour)}}, 1};
  Added a{{}, {}, 2};
  for (int d = 0; d < 2; ++d) {
    a.figures.push_back(uniform_figure(dancer_of(clip, d), palette(colour + d)));
    a.legend.push_back({fmt::format("{}: {}", name, kDancerPrefixes[d].substr(0, 1)), palette(colour + d)});
  }
  return a;
}

Added read_input(const Input& in, const ImportOptions& options, std::size_t colour) {
  std::error_code ec;
  if (!fs::exists(in.path, ec)) throw InputError(in.path.string(), 0, "", "no such file or folder");
  if (!fs::is_directory(in.path, ec)) return from_file(in.path, options, colour);
  if (fs::exists(in.path / "session.json")) return from_session(in.path, colour);
  if (fs::exists(in.path / "export.json")) return from_export(in.path, colour);
  throw InputError(in.path.string(), 0, "", "is a folder without session.json or export.json (give the files in it)");
}

}  // namespace

Scene load_scene(const std::vector<Input>& inputs, const ImportOptions& options, std::vector<std::string>& notes) {
  Scene scene;
  std::size_t colour = 0;
  for (const Input& in : inputs) {
    Added a = read_input(in, options, colour);
    colour += a.colours_used;
    apply_range(a.figures, in);
    if (scene.figures.empty()) scene.fps = a.figures.front().clip.fps;
    for (StickFigure& f : a.figures) {
      if (f.clip.name.empty()) f.clip.name = in.path.filename().string();
      conform_rate(f, scene.fps, notes);
      scene.figures.push_back(std::move(f));
    }
    scene.legend.insert(scene.legend.end(), a.legend.begin(), a.legend.end());
  }
  return scene;
}

void set_trail_joints(Scene& scene, const std::vector<std::string>& names) {
  for (StickFigure& f : scene.figures) {
    if (names.empty()) {
      f.trail_joints = hand_and_foot_ends(f.clip.skeleton);
      continue;
    }
    f.trail_joints.clear();
    for (const std::string& n : names) {
      const auto j = f.clip.skeleton.find(n);
      if (!j)
        throw ParameterError(fmt::format("--trail-joints: {} has no joint '{}' (it has {}, ...)", f.clip.name, n,
                                         f.clip.skeleton.names.front()));
      f.trail_joints.push_back(static_cast<int>(*j));
    }
  }
}

void cut_scene(Scene& scene, std::size_t begin, std::size_t end) {
  const std::size_t n = scene.frames();
  if (begin >= n)
    throw ParameterError(fmt::format("--start: frame {} is past the scene's end ({} frames, {:.2f} s)", begin, n,
                                     n / scene.fps));
  if (end <= begin) throw ParameterError("--end: must be after --start");
  end = std::min(end, n);
  for (StickFigure& f : scene.figures) {
    const std::size_t last = f.clip.frames() - 1;
    cut_figure(f, std::min(begin, last), std::min(end, f.clip.frames()));
  }
}

}  // namespace chor::render
