#include "motion/import.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>

#include <fmt/format.h>

#include "common/errors.hpp"
#include "motion/bvh.hpp"
#include "motion/clip_store.hpp"
#include "motion/floor.hpp"
#include "motion/kinect_csv.hpp"
#include "motion/resample.hpp"

namespace chor {

namespace fs = std::filesystem;

namespace {

bool is_motion_file(const fs::path& p) {
  const std::string ext = p.extension().string();
  if (ext == ".bvh" || ext == ".csv") return true;
  // A chor clip is its JSON sidecar; the .npy beside it is not a second clip.
  return ext == ".json" && p.filename().string().find(".confidence") == std::string::npos;
}

}  // namespace

SkeletonMode parse_skeleton_mode(const std::string& text) {
  if (text == "kinect25") return SkeletonMode::Kinect25;
  if (text == "native") return SkeletonMode::Native;
  throw ParameterError(fmt::format("--skeleton: '{}' is not kinect25 or native", text));
}

std::string to_string(SkeletonMode mode) { return mode == SkeletonMode::Kinect25 ? "kinect25" : "native"; }

FpsOverride parse_fps_override(const std::string& text) {
  FpsOverride o;
  std::string number = text;
  if (const auto eq = text.rfind('='); eq != std::string::npos) {
    o.path_contains = text.substr(0, eq);
    number = text.substr(eq + 1);
  }
  const auto [end, ec] = std::from_chars(number.data(), number.data() + number.size(), o.fps);
  if (ec != std::errc() || end != number.data() + number.size() || !(o.fps > 0) || o.fps > 100000)
    throw ParameterError(fmt::format("--fps-in: '{}' is not a positive frame rate (N or PATTERN=N)", text));
  return o;
}

std::vector<fs::path> collect_motion_files(const std::vector<fs::path>& inputs) {
  std::vector<fs::path> files;
  for (const fs::path& in : inputs) {
    std::error_code ec;
    if (fs::is_directory(in, ec)) {
      std::vector<fs::path> found;
      for (const auto& e : fs::recursive_directory_iterator(in))
        if (e.is_regular_file() && is_motion_file(e.path())) found.push_back(e.path());
      std::sort(found.begin(), found.end());
      files.insert(files.end(), found.begin(), found.end());
    } else if (fs::exists(in, ec)) {
      files.push_back(in);
    } else {
      throw InputError(in.string(), 0, "", "no such file or folder");
    }
  }
  return files;
}

bool is_chor_clip_file(const fs::path& file) {
  const std::string ext = file.extension().string();
  return ext == ".json" || ext == ".npy";
}

double fps_override_for(const fs::path& file, const ImportOptions& options, double stated_fps) {
  const bool chor_clip = is_chor_clip_file(file);
  const FpsOverride* chosen = nullptr;
  for (const FpsOverride& o : options.fps_in) {
    if (o.path_contains.empty() ? !chor_clip : file.string().find(o.path_contains) != std::string::npos) chosen = &o;
  }
  if (!chosen) return 0;
  if (!chor_clip) return chosen->fps;
  if (std::abs(chosen->fps - stated_fps) > 1e-9 * std::max(1.0, stated_fps))
    throw ParameterError(fmt::format("--fps-in {}={:g}: {} is a chor clip at {:g} fps, which it states itself (--fps-in "
                                     "sets the rate of BVH and Kinect CSV files; leave the clip out of the pattern)",
                                     chosen->path_contains, chosen->fps, file.string(), stated_fps));
  return 0;
}

Clip read_motion_file(const fs::path& file, const ImportOptions& options) {
  const std::string ext = file.extension().string();
  Clip clip;
  if (ext == ".bvh") {
    clip = read_bvh(file, {.metres_per_unit = options.metres_per_unit, .fps_override = fps_override_for(file, options)});
  } else if (ext == ".csv") {
    clip = read_kinect_csv(file);
    if (const double fps = fps_override_for(file, options); fps > 0) clip.fps = clip.source.fps = fps;
  } else if (is_chor_clip_file(file)) {
    clip = load_clip(file);
    fps_override_for(file, options, clip.fps);  // a chor clip keeps its rate; a pattern that contradicts it is refused
  } else {
    throw InputError(file.string(), 0, "", "unknown file type (expected .bvh, .csv, or a chor clip .json/.npy)");
  }
  check_finite(clip, file.string());
  if (!options.keep_height && !is_chor_clip_file(file)) stand_on_floor(clip);
  return clip;
}

MapChoice kinect25_map_of(const Clip& clip, const ImportOptions& options) {
  if (options.joint_map) return {*options.joint_map, static_cast<int>(options.joint_map->targets.size()), {}};
  return kinect25_map_for(clip.skeleton, clip.source.path.empty() ? clip.name : clip.source.path);
}

Clip import_clip(const fs::path& file, const ImportOptions& options, MapChoice* chosen) {
  return import_read_clip(read_motion_file(file, options), file, options, chosen);
}

Clip import_read_clip(Clip clip, const fs::path& file, const ImportOptions& options, MapChoice* chosen) {
  // Retargeting a couple would map one body and drop the other; corpora of couples come from their partners' files.
  if (clip.skeleton.dancers() != 1)
    throw InputError(file.string(), 0, "skeleton",
                     fmt::format("holds {} dancers (a couple clip): import its partners' own files with --couples",
                                 clip.skeleton.dancers()));
  if (options.skeleton == SkeletonMode::Kinect25 && !clip.skeleton.same_joints(kinect25_skeleton())) {
    MapChoice map = kinect25_map_of(clip, options);
    clip = retarget(clip, kinect25_skeleton(), map.map);
    if (chosen) *chosen = std::move(map);
  }
  if (options.fps > 0) clip = resample(clip, options.fps);
  return clip;
}

}  // namespace chor
