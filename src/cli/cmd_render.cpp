// chor render: motion files, sessions and session exports -> a stick-figure
// video (mp4, gif) or a PNG contact sheet of evenly spaced frames.
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <optional>
#include <regex>

#include <fmt/format.h>

#include "cli/commands.hpp"
#include "cli/motion_files.hpp"
#include "common/errors.hpp"
#include "render/camera.hpp"
#include "render/scene.hpp"
#include "render/stick_figure.hpp"
#include "render/render.hpp"
#include "render/video.hpp"
#include "render/vocabulary_sheet.hpp"
#include "generate/notation.hpp"
#include "model/model.hpp"
#include "model/vocabulary_file.hpp"

namespace chor::cli {

namespace {

// Bounds that keep a typo from asking for hours of encoding or gigabytes of image.
constexpr int kMinSide = 16, kMaxSide = 4096, kMaxSheetSide = 16384;
constexpr std::size_t kMaxFrames = 200000;  // about 1 h 50 min at 30 fps
constexpr int kMaxSheetFrames = 100;
constexpr double kMaxSeconds = 1e6;  // --start/--end: far past any recording, well inside a frame count

struct RenderArgs {
  std::vector<std::string> inputs;
  std::string output, size = "640x480", trail_joints;
  std::vector<std::string> fps_in;
  std::string units = "cm";
  double yaw = 30, elevation = 15, trail_seconds = 1, start = 0;
  std::optional<double> end;  // none: to the end of the longest input
  bool orthographic = false, world_yaw = false, trails = false, quiet = false, keep_height = false;
  int sheet = 12;
  std::string camera = "auto";
  bool follow = false;
  std::string vocabulary;  // a vocabulary run to draw as a sheet, in place of the inputs
  int poses = 5;
};

std::pair<int, int> parse_size(const std::string& text) {
  static const std::regex re(R"((\d{1,6})x(\d{1,6}))");
  std::smatch m;
  if (!std::regex_match(text, m, re)) throw ParameterError(fmt::format("--size {}: give WIDTHxHEIGHT, as 640x480", text));
  const int w = std::stoi(m[1].str()), h = std::stoi(m[2].str());
  if (w < kMinSide || h < kMinSide || w > kMaxSide || h > kMaxSide)
    throw ParameterError(fmt::format("--size {}: each side must be {} to {} pixels", text, kMinSide, kMaxSide));
  return {w, h};
}

std::vector<std::string> split_names(const std::string& text) {
  std::vector<std::string> names;
  for (std::size_t start = 0; start <= text.size();) {
    const std::size_t comma = std::min(text.find(',', start), text.size());
    if (comma > start) names.push_back(text.substr(start, comma - start));
    start = comma + 1;
  }
  return names;
}

void check_settings(const RenderArgs& a) {
  if (!std::isfinite(a.yaw)) throw ParameterError("--yaw: must be a number of degrees");
  if (!(a.trail_seconds > 0 && a.trail_seconds <= 60)) throw ParameterError("--trail-seconds: must be above 0 and at most 60");
  if (a.sheet < 1 || a.sheet > kMaxSheetFrames)
    throw ParameterError(fmt::format("--sheet: must be 1 to {} frames", kMaxSheetFrames));
  if (!(a.start >= 0 && a.start <= kMaxSeconds))
    throw ParameterError(fmt::format("--start: seconds must be 0 to {:g}", kMaxSeconds));
  if (a.end && !(*a.end > a.start && *a.end <= kMaxSeconds))
    throw ParameterError(fmt::format("--end: must be after --start and at most {:g} s", kMaxSeconds));
}

render::Scene read_scene(const RenderArgs& a) {
  std::vector<render::Input> inputs;
  for (const std::string& text : a.inputs) {
    const PrimeSpec spec = parse_prime(text, "FILES");
    inputs.push_back({spec.file, spec.range});
  }
  std::vector<std::string> notes;
  render::Scene scene = render::load_scene(inputs, generate::import_options({{}, {}, a.fps_in, a.units, {}, a.keep_height}), notes);
  const auto begin = static_cast<std::size_t>(std::llround(a.start * scene.fps));
  const std::size_t end = a.end ? static_cast<std::size_t>(std::llround(*a.end * scene.fps)) : scene.frames();
  if (begin > 0 || end < scene.frames()) render::cut_scene(scene, begin, std::max(end, begin + 1));
  if (scene.frames() > kMaxFrames)
    throw ParameterError(fmt::format("the render would be {} frames ({:.0f} s); at most {} (cut it with --start/--end)",
                                     scene.frames(), scene.frames() / scene.fps, kMaxFrames));
  if (a.trails || !a.trail_joints.empty()) render::set_trail_joints(scene, split_names(a.trail_joints));
  if (!a.quiet)
    for (const std::string& n : notes) fmt::print(stderr, "note: {}\n", n);
  return scene;
}

// A vocabulary's symbols, a strip of its prototype's poses each (render/vocabulary_sheet.hpp).
void render_vocabulary(const RenderArgs& a) {
  if (!a.inputs.empty()) throw ParameterError("--vocabulary: draws a run's symbols; give it or FILES, not both");
  if (render::output_kind(a.output) != render::OutputKind::Png)
    throw ParameterError(fmt::format("-o {}: a vocabulary is drawn as a sheet, a .png", a.output));
  const model::Model m = model::load_run(a.vocabulary);
  generate::require_vocabulary(m, "render --vocabulary");
  const model::Vocabulary v = model::load_vocabulary(a.vocabulary);
  render::write_vocabulary_sheet(a.output, v, a.vocabulary, m.skeleton, {.poses = a.poses});
  fmt::print("wrote {} ({} symbols, {} poses each)\n", a.output, v.symbols.size(), a.poses);
}

void run_render(const RenderArgs& a) {
  if (!a.vocabulary.empty()) return render_vocabulary(a);
  if (a.inputs.empty()) throw ParameterError("FILES: give the motion to draw (or --vocabulary RUN)");
  const render::OutputKind kind = render::output_kind(a.output);  // the parameters first: before any reading
  const std::filesystem::path folder = std::filesystem::path(a.output).parent_path();
  if (!folder.empty() && !std::filesystem::is_directory(folder))
    throw ParameterError(fmt::format("-o {}: there is no folder {} to write to", a.output, folder.string()));
  const auto [width, height] = parse_size(a.size);
  check_settings(a);
  if (kind == render::OutputKind::Png) {
    const render::SheetLayout l = render::sheet_layout(static_cast<std::size_t>(a.sheet), width, height);
    if (l.columns * width > kMaxSheetSide || l.rows * height > kMaxSheetSide)
      throw ParameterError(fmt::format("--sheet {} at --size {}: the sheet would be {}x{} pixels; at most {} a side",
                                       a.sheet, a.size, l.columns * width, l.rows * height, kMaxSheetSide));
  }
  const render::Scene scene = read_scene(a);
  if (!a.quiet)
    fmt::print(stderr, "scene  {} figure(s), {} frames ({:.2f} s at {:g} fps)\n", scene.figures.size(), scene.frames(),
               scene.frames() / scene.fps, scene.fps);
  const render::View view{width,
                          height,
                          a.yaw,
                          a.world_yaw,
                          a.elevation,
                          a.orthographic,
                          a.trail_seconds,
                          a.trails || !a.trail_joints.empty(),
                          a.sheet,
                          a.follow ? render::CameraMode::Follow : render::parse_camera_mode(a.camera)};
  const bool progress = !a.quiet && ::isatty(2) && kind != render::OutputKind::Png;  // a counter on a terminal only
  const std::size_t drawn = render::render_scene(scene, a.output, view, [&](std::size_t t, std::size_t frames) {
    if (progress && (t % 30 == 0 || t + 1 == frames)) fmt::print(stderr, "\rframe  {}/{}", t + 1, frames);
  });
  if (progress) fmt::print(stderr, "\n");
  if (kind == render::OutputKind::Png)
    fmt::print("wrote {} ({} frames of {}, {}x{} each)\n", a.output, drawn, scene.frames(), width, height);
  else
    fmt::print("wrote {} ({} frames, {:.2f} s at {:g} fps, {}x{})\n", a.output, scene.frames(),
               scene.frames() / scene.fps, scene.fps, width, height);
}

}  // namespace

void add_render_command(CLI::App& app) {
  auto a = std::make_shared<RenderArgs>();
  CLI::App* cmd = app.add_subcommand("render", "Draw motion as a stick figure: an mp4 or gif video, or a PNG contact sheet");
  cmd->add_option("FILES", a->inputs,
                  "BVH, Kinect CSV or chor clip files (FILE[:START-END] in the file's frames), session folders or "
                  "session export folders, drawn together in one scene");
  cmd->add_option("--vocabulary", a->vocabulary,
                  "A vocabulary run (chor train --vocabulary) drawn as a PNG sheet of its symbols, in place of FILES");
  cmd->add_option("--poses", a->poses, "With --vocabulary: poses in each symbol's strip")->capture_default_str();
  cmd->add_option("-o,--output", a->output, "out.mp4, out.gif or out.png (a contact sheet)")->required();
  cmd->add_option("--size", a->size, "WIDTHxHEIGHT of a frame in pixels (mp4: even)")->capture_default_str();
  cmd->add_option("--yaw", a->yaw,
                  "Camera direction around the vertical, degrees from the front of the first figure (its facing "
                  "in its first second, from its hips); positive turns the camera counterclockwise seen from above")
      ->capture_default_str();
  cmd->add_flag("--world-yaw", a->world_yaw, "Measure --yaw in the world instead: 0 looks from +Z, 90 from +X");
  cmd->add_option("--elevation", a->elevation, "Camera height, degrees above the horizon")->capture_default_str();
  cmd->add_flag("--orthographic", a->orthographic, "Orthographic instead of perspective projection");
  cmd->add_option("--camera", a->camera,
                  "fit: one camera fitted to the whole motion; follow: a camera that follows the figures' roots "
                  "(smoothed over a second) at a fixed distance; auto: follow only figures that travel far")
      ->capture_default_str()
      ->check(CLI::IsMember({"auto", "fit", "follow"}));
  cmd->add_flag("--follow", a->follow, "Same as --camera follow");
  cmd->add_flag("--trails", a->trails, "Draw the recent paths of the hands and feet");
  cmd->add_option("--trail-joints", a->trail_joints, "Comma-separated joint names to draw trails of (implies --trails)");
  cmd->add_option("--trail-seconds", a->trail_seconds, "Length of a trail")->capture_default_str();
  cmd->add_option("--sheet", a->sheet, "Frames on a PNG contact sheet, evenly spaced")->capture_default_str();
  cmd->add_option("--start", a->start, "Seconds into the scene to start at")->capture_default_str();
  cmd->add_option("--end", a->end, "Seconds into the scene to end at (default: the longest input's end)");
  cmd->add_option("--fps-in", a->fps_in, "A BVH or Kinect CSV file's frame rate (N or PATTERN=N), as chor import; a chor clip keeps "
                  "its own");
  cmd->add_option("--units", a->units, "BVH length unit: m, cm, mm, in or ft")->capture_default_str();
  cmd->add_flag("--keep-height", a->keep_height,
                "BVH and Kinect CSV files' own heights (by default each stands on the floor, as chor import puts it)");
  cmd->add_flag("-q,--quiet", a->quiet, "No scene and note lines on stderr");
  cmd->callback([a] { run_render(*a); });
}

}  // namespace chor::cli
