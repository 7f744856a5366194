// chor import: recordings -> clips on one skeleton and rate -> a corpus on disk.
#include <cstdio>
#include <filesystem>
#include <set>
#include <string>

#include <fmt/format.h>

#include "cli/commands.hpp"
#include "cli/summary.hpp"
#include "common/errors.hpp"
#include "motion/corpus.hpp"
#include "motion/bvh.hpp"
#include "motion/import.hpp"

namespace chor::cli {

namespace fs = std::filesystem;

namespace {

struct ImportArgs {
  std::vector<std::string> inputs;
  std::string output;
  std::vector<std::string> fps_in;
  double fps = 30;
  std::string skeleton = "kinect25";
  std::string joint_map;
  std::string units = "cm";
  double val_fraction = 0.1;
  std::string split = "auto";
  std::uint64_t seed = 1;
  bool force = false;
  bool quiet = false;
  bool show_map = false;
};

// A clip's name in the corpus: the input folder's name and the path below it,
// without extension ("salsa/01"), so that clips of different folders differ.
std::string clip_name(const fs::path& file, const std::vector<std::string>& inputs) {
  for (const std::string& in : inputs) {
    std::error_code ec;
    if (!fs::is_directory(in, ec)) continue;
    const fs::path rel = fs::relative(file, in, ec);
    if (ec || rel.empty() || *rel.begin() == "..") continue;
    const fs::path folder = fs::weakly_canonical(in, ec).filename();
    return (folder / rel.parent_path() / rel.stem()).generic_string();
  }
  return file.stem().string();
}

ImportOptions to_options(const ImportArgs& a) {
  ImportOptions o;
  for (const std::string& f : a.fps_in) o.fps_in.push_back(parse_fps_override(f));
  if (a.fps < 0) throw ParameterError("--fps must be positive (or 0 to keep each file's rate)");
  o.fps = a.fps;
  o.skeleton = parse_skeleton_mode(a.skeleton);
  if (!a.joint_map.empty()) o.joint_map = load_joint_map(a.joint_map);
  o.metres_per_unit = chor::metres_per_unit(a.units);
  return o;
}

// Each distinct map once: its convention and synthesised joints, and with
// --show-map every joint's sources and the rule that chose them.
void report_map(const MapChoice& map, const ImportArgs& a, std::set<std::string>& shown) {
  if (map.map.targets.empty()) return;  // the file was on Kinect25 already
  const std::string text = describe(map);
  if (!shown.insert(text).second) return;
  if (a.show_map) fmt::print("{}", text);
  else if (!a.quiet) fmt::print(stderr, "{}\n", text.substr(0, text.find('\n')));
}

void run_import(const ImportArgs& a) {
  const ImportOptions options = to_options(a);
  std::vector<fs::path> inputs(a.inputs.begin(), a.inputs.end());
  const std::vector<fs::path> files = collect_motion_files(inputs);
  if (files.empty()) throw ParameterError("no motion files (.bvh, .csv, chor clip .json) found in the inputs");
  std::vector<Clip> clips;
  std::set<std::string> maps_shown;
  for (const fs::path& f : files) {
    MapChoice map;
    Clip c = import_clip(f, options, &map);
    report_map(map, a, maps_shown);
    c.name = clip_name(f, a.inputs);
    if (!a.quiet)
      fmt::print(stderr, "  {:<40} {:>6} frames at {:g} fps (from {:g} fps)\n", c.name, c.frames(), c.fps,
                 c.source.fps);
    if (c.frames() < 2) {
      fmt::print(stderr, "  skipping {}: fewer than 2 frames\n", c.name);
      continue;
    }
    clips.push_back(std::move(c));
  }
  const Corpus corpus = build_corpus(std::move(clips), {a.val_fraction, a.split, a.seed}, to_string(options.skeleton));
  save_corpus(corpus, a.output, a.force);
  fmt::print("corpus {}\n", a.output);
  print_corpus_summary(corpus);
}

}  // namespace

void add_import_command(CLI::App& app) {
  auto args = std::make_shared<ImportArgs>();
  CLI::App* cmd = app.add_subcommand("import", "Turn motion-capture files (BVH, Kinect v2 CSV) into a training corpus");
  cmd->add_option("inputs", args->inputs, "Files or folders (searched recursively)")->required();
  cmd->add_option("-o,--output", args->output, "Corpus folder to write")->required();
  cmd->add_option("--fps-in", args->fps_in,
                  "Input frame rate: N for every file, or PATTERN=N for files whose path contains PATTERN "
                  "(e.g. salsa=60); repeatable");
  cmd->add_option("--fps", args->fps, "Target frame rate (0 keeps each file's)")->capture_default_str();
  cmd->add_option("--skeleton", args->skeleton, "kinect25 (the paper's 25 joints) or native")
      ->capture_default_str()
      ->check(CLI::IsMember({"kinect25", "native"}));
  cmd->add_option("--joint-map", args->joint_map,
                  "JSON map {\"KinectJoint\": \"sourceJoint\" | [..]} for BVH skeletons "
                  "(default: the naming convention the joints fit)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--units", args->units, "BVH length unit: m, cm, mm, in or ft")->capture_default_str();
  cmd->add_option("--val-fraction", args->val_fraction, "Share of frames held out for validation")->capture_default_str();
  cmd->add_option("--split", args->split, "auto, clips (whole clips) or chunks (the end of every clip)")
      ->capture_default_str()
      ->check(CLI::IsMember({"auto", "clips", "chunks"}));
  cmd->add_option("--seed", args->seed, "Seed of the validation choice")->capture_default_str();
  cmd->add_flag("--force", args->force, "Replace an existing corpus");
  cmd->add_flag("-q,--quiet", args->quiet, "Print only the summary");
  cmd->add_flag("--show-map", args->show_map,
                "Print the map onto Kinect25 chosen for each skeleton: every joint's sources and the rule that chose them");
  cmd->callback([args] { run_import(*args); });
}

}  // namespace chor::cli
