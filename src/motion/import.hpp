// From recordings on disk to clips on the canonical skeleton and frame rate:
// read (BVH, Kinect CSV, chor clip), retarget, resample.
#pragma once
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "motion/clip.hpp"
#include "motion/joint_conventions.hpp"
#include "motion/retarget.hpp"

namespace chor {

enum class SkeletonMode { Kinect25, Native };
SkeletonMode parse_skeleton_mode(const std::string& text);
std::string to_string(SkeletonMode mode);

// "--fps-in 60" sets the rate of every BVH and Kinect CSV file (formats whose
// header can lie); "--fps-in salsa=60" only those whose path contains "salsa".
// A chor clip (.json/.npy) always keeps the rate it states: a bare N passes it
// by, and a PATTERN=N that matches it with another rate is refused.
struct FpsOverride {
  std::string path_contains;  // empty: every file
  double fps = 0;
};
FpsOverride parse_fps_override(const std::string& text);

struct ImportOptions {
  std::vector<FpsOverride> fps_in;     // the last one that matches wins
  double fps = 30;                     // target rate; 0 keeps each file's rate
  SkeletonMode skeleton = SkeletonMode::Kinect25;
  std::optional<JointMap> joint_map;   // for BVH to Kinect25; default: the naming convention the joints fit
  double metres_per_unit = 0.01;       // BVH length unit
  bool keep_height = false;            // --keep-height: the file's own heights, not stood on the floor (floor.hpp)
};

// Files under `inputs` (folders are searched recursively) that chor can read,
// sorted by path so that imports are reproducible. Throws InputError for a missing path.
std::vector<std::filesystem::path> collect_motion_files(const std::vector<std::filesystem::path>& inputs);

// The one rule for --fps-in: the input rate `options` sets for `file`, or 0
// to use the file's own. The last override that applies wins: a bare one
// applies to BVH and Kinect CSV files, a PATTERN=N to any file whose path
// contains PATTERN. For a chor clip (stated_fps: the rate it states) it is
// always 0; a PATTERN=N of another rate than stated_fps is a ParameterError
// naming --fps-in, the pattern and the file.
double fps_override_for(const std::filesystem::path& file, const ImportOptions& options, double stated_fps = 0);

// A chor clip: .json (its sidecar) or .npy.
bool is_chor_clip_file(const std::filesystem::path& file);

// Reads one file without changing skeleton or rate. A BVH or Kinect CSV
// recording is stood on the floor (floor.hpp: its lowest feet at y = 0, the
// move in source.floor_shift_m) unless options.keep_height; a chor clip
// (.json/.npy: imported, or generated) keeps its heights, on the floor chor
// stood it on, so that a generated partner and its leader's file stay
// together.
Clip read_motion_file(const std::filesystem::path& file, const ImportOptions& options = {});

// The map that puts `clip` on Kinect25: the options' map file, else the
// naming convention its joints fit (InputError naming the file if none does).
MapChoice kinect25_map_of(const Clip& clip, const ImportOptions& options);

// Reads one file and brings it to the options' skeleton and rate; `chosen`,
// if given, receives the map that put it on Kinect25 (left alone if none did).
// One dancer a file: a couple clip is an InputError (couple_import.hpp builds couples).
Clip import_clip(const std::filesystem::path& file, const ImportOptions& options, MapChoice* chosen = nullptr);
// The same for a clip read already (read_motion_file) from `file`.
Clip import_read_clip(Clip clip, const std::filesystem::path& file, const ImportOptions& options,
                      MapChoice* chosen = nullptr);

}  // namespace chor
