// chor import: recordings -> clips on one skeleton and rate -> a corpus on disk.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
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
  o.keep_height = a.keep_height;
  if (a.inputs.empty() && a.pair_map.empty())
    throw ParameterError("no inputs: give the files or folders to import (or, with --couples, a --pair-map)");
  if (a.couples && a.split == "chunks")
    throw ParameterError("--split chunks with --couples: a couple corpus holds out whole takes, so that no take is "
                         "in both training and validation; leave --split out (couples split by clips)");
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

std::vector<fs::path> found_files(const ImportArgs& a) {
  const std::vector<fs::path> files = collect_motion_files(std::vector<fs::path>(a.inputs.begin(), a.inputs.end()));
  if (files.empty()) throw ParameterError("no motion files (.bvh, .csv, chor clip .json) found in the inputs");
  return files;
}

// The table's note of how far a recording was moved onto the floor (floor.hpp):
// none under kFloorReportM, or with --keep-height, or for a chor clip.
std::string floor_note(const Clip& c, const fs::path& file, const ImportOptions& options) {
  if (options.keep_height || is_chor_clip_file(file)) return "";
  if (!c.source.floor_shift_m) return ", no foot joints: heights kept as in the file";
  const double shift = *c.source.floor_shift_m;
  return std::abs(shift) > kFloorReportM ? fmt::format(", stood on the floor: y {:+.3f} m", shift) : "";
}

// ---------------------------------------------------------------- couples

// With --pair-map and inputs, the map's files must be exactly those found in
// the inputs (the map itself aside, should it lie among them).
void check_map_covers_inputs(const std::vector<CouplePaths>& pairs, const ImportArgs& a) {
  const fs::path map = fs::weakly_canonical(a.pair_map);
  std::map<fs::path, fs::path> found;  // canonical -> as found
  for (const fs::path& f : found_files(a))
    if (fs::weakly_canonical(f) != map) found.emplace(fs::weakly_canonical(f), f);
  std::set<fs::path> mapped;
  for (std::size_t i = 0; i < pairs.size(); ++i)
    for (std::size_t k = 0; k < 2; ++k) {
      const fs::path& f = k == 0 ? pairs[i].a : pairs[i].b;
      mapped.insert(fs::weakly_canonical(f));
      if (!found.count(fs::weakly_canonical(f)))
        throw InputError(a.pair_map, 0, fmt::format("pairs[{}][{}]", i, k),
                         fmt::format("'{}' is not among the files found in the inputs (give no inputs to import "
                                     "the map's pairs alone)", f.string()));
    }
  for (const auto& [canonical, f] : found)
    if (!mapped.count(canonical))
      throw InputError(f.string(), 0, "couples", fmt::format("is in none of {}'s pairs", a.pair_map));
}

// The takes: the inputs' files paired by number, or the pair map's pairs.
std::vector<CouplePaths> find_couples(const ImportArgs& a) {
  if (a.pair_map.empty()) return pair_by_number(found_files(a), a.couple_offset);
  std::vector<CouplePaths> pairs = read_pair_map(a.pair_map);
  if (!a.inputs.empty()) check_map_covers_inputs(pairs, a);
  return pairs;
}

// A couple's name in the corpus: A's, "+" and B's ("salsa/01+16"), B's stem
// alone when both sit in one folder.
std::string couple_name(const CouplePaths& pair, const std::vector<std::string>& roots) {
  const fs::path a = clip_name(pair.a, roots), b = clip_name(pair.b, roots);
  return a.string() + "+" + (a.parent_path() == b.parent_path() ? b.filename() : b).string();
}

std::vector<Clip> import_couples(const ImportArgs& a, const ImportOptions& options) {
  const std::vector<CouplePaths> pairs = find_couples(a);
  // Names below the inputs' folders, or the map's when it alone names the files.
  const fs::path map_folder = fs::path(a.pair_map).parent_path();
  const std::vector<std::string> roots =
      a.inputs.empty() ? std::vector<std::string>{map_folder.empty() ? "." : map_folder.string()} : a.inputs;
  std::vector<Clip> clips;
  std::set<std::string> maps_shown;
  for (const CouplePaths& pair : pairs) {
    CoupleReport report;
    Clip c = import_couple(pair, options, couple_name(pair, roots), &report);
    for (const MapChoice& map : report.maps) report_map(map, a, maps_shown);
    const std::string cut = report.frames[0] == report.frames[1]
                                ? ""
                                : fmt::format(", {} and {} frames cut to their overlap", report.frames[0],
                                              report.frames[1]);
    if (!a.quiet)
      fmt::print(stderr, "  {:<40} {:>6} frames at {:g} fps (from {:g} fps): {} + {}{}{}\n", c.name, c.frames(), c.fps,
                 c.source.fps, pair.a.filename().string(), pair.b.filename().string(), cut,
                 floor_note(c, pair.a, options));
    if (c.frames() < 2) {
      fmt::print(stderr, "  skipping {}: fewer than 2 frames\n", c.name);
      continue;
    }
    clips.push_back(std::move(c));
  }
  return clips;
}

// ---------------------------------------------------------------- single dancers

std::vector<Clip> import_files(const ImportArgs& a, const ImportOptions& options) {
  const std::vector<fs::path> files = found_files(a);
  std::vector<Clip> clips;
  std::set<std::string> maps_shown;
  for (const fs::path& f : files) {
    MapChoice map;
    Clip c = import_clip(f, options, &map);
    report_map(map, a, maps_shown);
    c.name = clip_name(f, a.inputs);
    if (!a.quiet)
      fmt::print(stderr, "  {:<40} {:>6} frames at {:g} fps (from {:g} fps){}\n", c.name, c.frames(), c.fps,
                 c.source.fps, floor_note(c, f, options));
    if (c.frames() < 2) {
      fmt::print(stderr, "  skipping {}: fewer than 2 frames\n", c.name);
      continue;
    }
    clips.push_back(std::move(c));
  }
  return clips;
}

void run_import(const ImportArgs& a) {
  const ImportOptions options = to_options(a);
  std::vector<Clip> clips = a.couples ? import_couples(a, options) : import_files(a, options);
  // A couple corpus's validation is whole takes: "auto" is "clips" (build_corpus never cuts a couple).
  const std::string skeleton = to_string(options.skeleton) + (a.couples ? std::string(kCoupleSuffix) : "");
  const SplitOptions split{a.val_fraction, a.couples ? "clips" : a.split, a.seed};
  const Corpus corpus = build_corpus(std::move(clips), split, skeleton);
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
