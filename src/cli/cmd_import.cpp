// chor import: recordings -> clips on one skeleton and rate -> a corpus on disk.
#include <cmath>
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
#include "motion/couple_import.hpp"
#include "motion/floor.hpp"
#include "motion/corpus_import.hpp"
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
  bool keep_height = false;  // the files' own heights, not stood on the floor
  bool couples = false;  // pairs of files, each a dancer, as couple clips
  int couple_offset = kDefaultCoupleOffset;
  std::string pair_map;
};

// The sources and how to read them, from the flags.
CorpusSources to_sources(const ImportArgs& a) {
  CorpusSources s;
  ImportOptions& o = s.options;
  for (const std::string& f : a.fps_in) o.fps_in.push_back(parse_fps_override(f));
  o.fps = a.fps;
  o.skeleton = parse_skeleton_mode(a.skeleton);
  if (!a.joint_map.empty()) o.joint_map = load_joint_map(a.joint_map);
  o.metres_per_unit = chor::metres_per_unit(a.units);
  o.keep_height = a.keep_height;
  s.inputs = a.inputs;
  s.split = {a.val_fraction, a.split, a.seed};
  s.couples = a.couples;
  s.couple_offset = a.couple_offset;
  s.pair_map = a.pair_map;
  check_sources(s);
  return s;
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

// The table's note of how far a recording was moved onto the floor (floor.hpp):
// none under kFloorReportM, or with --keep-height, or for a chor clip.
std::string floor_note(const Clip& c, const fs::path& file, const ImportOptions& options) {
  if (options.keep_height || is_chor_clip_file(file)) return "";
  if (!c.source.floor_shift_m) return ", no foot joints: heights kept as in the file";
  const double shift = *c.source.floor_shift_m;
  return std::abs(shift) > kFloorReportM ? fmt::format(", stood on the floor: y {:+.3f} m", shift) : "";
}

// One line of the table for each clip as it is imported.
void report_clip(const ImportedClip& in, const ImportArgs& a, const ImportOptions& options,
                 std::set<std::string>& maps_shown) {
  for (const MapChoice& map : in.maps) report_map(map, a, maps_shown);
  const Clip& c = in.clip;
  if (!a.quiet) {
    std::string files;
    if (in.partner) {
      files = fmt::format(": {} + {}", in.file.filename().string(), in.partner->filename().string());
      if (in.dancer_frames[0] != in.dancer_frames[1])
        files += fmt::format(", {} and {} frames cut to their overlap", in.dancer_frames[0], in.dancer_frames[1]);
    }
    fmt::print(stderr, "  {:<40} {:>6} frames at {:g} fps (from {:g} fps){}{}\n", c.name, c.frames(), c.fps,
               c.source.fps, files, floor_note(c, in.file, options));
  }
  if (in.skipped) fmt::print(stderr, "  skipping {}: fewer than 2 frames\n", c.name);
}

void run_import(const ImportArgs& a) {
  const CorpusSources sources = to_sources(a);
  std::set<std::string> maps_shown;
  const Corpus corpus = import_corpus(
      sources, [&](const ImportedClip& in) { report_clip(in, a, sources.options, maps_shown); });
  save_corpus(corpus, a.output, a.force);
  fmt::print("corpus {}\n", a.output);
  print_corpus_summary(corpus);
}

}  // namespace

void add_import_command(CLI::App& app) {
  auto args = std::make_shared<ImportArgs>();
  CLI::App* cmd = app.add_subcommand("import", "Turn motion-capture files (BVH, Kinect v2 CSV) into a training corpus");
  cmd->add_option("inputs", args->inputs, "Files or folders (searched recursively); with --pair-map, optional");
  cmd->add_option("-o,--output", args->output, "Corpus folder to write")->required();
  cmd->add_option("--fps-in", args->fps_in,
                  "Input frame rate: N for every BVH and Kinect CSV file, or PATTERN=N for files whose path "
                  "contains PATTERN (e.g. salsa=60); repeatable. A chor clip keeps its own rate (a PATTERN=N "
                  "that contradicts it is refused)");
  cmd->add_option("--fps", args->fps, "Target frame rate (0 keeps each file's)")->capture_default_str();
  cmd->add_option("--skeleton", args->skeleton, "kinect25 (the paper's 25 joints) or native")
      ->capture_default_str()
      ->check(CLI::IsMember({"kinect25", "native"}));
  cmd->add_option("--joint-map", args->joint_map,
                  "JSON map {\"KinectJoint\": \"sourceJoint\" | [..]} for BVH skeletons "
                  "(default: the naming convention the joints fit)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--units", args->units, "BVH length unit: m, cm, mm, in or ft")->capture_default_str();
  cmd->add_flag("--keep-height", args->keep_height,
                "Keep the files' own heights (by default each recording is moved up or down so that its floor, the "
                "5th percentile of its lowest foot joint's height, is at y = 0; a couple's by one amount)");
  cmd->add_option("--val-fraction", args->val_fraction, "Share of frames held out for validation")->capture_default_str();
  cmd->add_option("--split", args->split, "auto, clips (whole clips) or chunks (the end of every clip)")
      ->capture_default_str()
      ->check(CLI::IsMember({"auto", "clips", "chunks"}));
  cmd->add_option("--seed", args->seed, "Seed of the validation choice")->capture_default_str();
  cmd->add_flag("--force", args->force, "Replace an existing corpus");
  cmd->add_flag("-q,--quiet", args->quiet, "Print only the summary");
  cmd->add_flag("--show-map", args->show_map,
                "Print the map onto Kinect25 chosen for each skeleton: every joint's sources and the rule that chose them");
  CLI::Option* couples = cmd->add_flag(
      "--couples", args->couples,
      "Import pairs of files, each a dancer of one take, as couple clips (2 x 25 joints, A: then B:); validation "
      "holds out whole takes. Pairs by number (file N with N+15, as CMU's salsa) or --pair-map");
  cmd->add_option("--couple-offset", args->couple_offset, "With --couples: file N pairs with file N+OFFSET")
      ->capture_default_str()
      ->needs(couples);
  cmd->add_option("--pair-map", args->pair_map,
                  "With --couples: JSON {\"pairs\": [[\"A.bvh\", \"B.bvh\"], ...]} naming the pairs (paths relative "
                  "to the map's folder); the inputs, if given, must be its files")
      ->check(CLI::ExistingFile)
      ->needs(couples)
      ->excludes("--couple-offset");
  cmd->callback([args] { run_import(*args); });
}

}  // namespace chor::cli
