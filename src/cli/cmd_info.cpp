// chor info: what a motion file or corpus holds.
#include <algorithm>
#include <cmath>
#include <filesystem>

#include <fmt/format.h>

#include "cli/commands.hpp"
#include "cli/summary.hpp"
#include "motion/corpus.hpp"
#include "motion/bvh.hpp"
#include "motion/import.hpp"

namespace chor::cli {

namespace fs = std::filesystem;

namespace {

struct InfoArgs {
  std::string file;
  std::vector<std::string> fps_in;
  std::string units = "cm";
  bool keep_height = false;
};

BoundingBox merge(BoundingBox a, const BoundingBox& b) {
  for (int k = 0; k < 3; ++k) {
    a.min[k] = std::min(a.min[k], b.min[k]);
    a.max[k] = std::max(a.max[k], b.max[k]);
  }
  return a;
}

void info_corpus(const fs::path& path) {
  const Corpus corpus = load_corpus(path);
  fmt::print("corpus       {}\n", path.string());
  print_corpus_summary(corpus);
  fmt::print("\n");
  print_skeleton(corpus.skeleton);
  if (!corpus.clips.empty()) {
    BoundingBox box = bounding_box(corpus.clips[0].clip);
    for (const CorpusClip& c : corpus.clips) box = merge(box, bounding_box(c.clip));
    print_bounding_box(box);
  }
}

void info_clip(const InfoArgs& a) {
  ImportOptions options;
  for (const std::string& f : a.fps_in) options.fps_in.push_back(parse_fps_override(f));
  options.metres_per_unit = chor::metres_per_unit(a.units);
  options.keep_height = a.keep_height;
  const Clip clip = read_motion_file(a.file, options);
  fmt::print("file         {}\n", a.file);
  fmt::print("format       {}\n", clip.source.format);
  fmt::print("frames       {}\n", clip.frames());
  fmt::print("rate         {:g} fps{}\n", clip.fps,
             clip.source.declared_fps > 0 && std::abs(clip.fps - clip.source.declared_fps) > 1e-6
                 ? fmt::format(" (the file says {:g})", clip.source.declared_fps)
                 : "");
  fmt::print("duration     {:.2f} s\n", clip.seconds());
  if (!clip.confidence.empty()) {
    std::size_t counts[3] = {0, 0, 0};
    for (std::uint8_t c : clip.confidence) ++counts[std::min<std::uint8_t>(c, 2)];
    fmt::print("tracking     {} tracked, {} inferred, {} not tracked (joint-frames)\n", counts[2], counts[1], counts[0]);
  }
  if (clip.source.floor_shift_m)
    fmt::print("floor        moved {:+.3f} m onto y = 0 (--keep-height: the file's own heights)\n",
               *clip.source.floor_shift_m);
  else if (!a.keep_height && !is_chor_clip_file(a.file))
    fmt::print("floor        not found (no foot joints): heights as in the file\n");
  print_bounding_box(bounding_box(clip));
  print_skeleton(clip.skeleton);
}

}  // namespace

void add_info_command(CLI::App& app) {
  auto args = std::make_shared<InfoArgs>();
  CLI::App* cmd = app.add_subcommand("info", "Print a file's skeleton, frames, rate, duration and bounding box");
  cmd->add_option("file", args->file, "A .bvh, Kinect .csv, chor clip (.json/.npy) or corpus folder")->required();
  cmd->add_option("--fps-in", args->fps_in, "Override a BVH or Kinect CSV file's frame rate (N or PATTERN=N); a chor clip keeps its own");
  cmd->add_option("--units", args->units, "BVH length unit: m, cm, mm, in or ft")->capture_default_str();
  cmd->add_flag("--keep-height", args->keep_height,
                "The file's own heights (by default a BVH or Kinect CSV recording stands on the floor, as chor import "
                "puts it)");
  cmd->callback([args] {
    if (is_corpus(args->file)) info_corpus(args->file);
    else info_clip(*args);
  });
}

}  // namespace chor::cli
