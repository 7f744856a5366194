#include "motion/clip_store.hpp"

#include <cmath>

#include <fmt/format.h>

#include "common/atomic_file.hpp"
#include "common/errors.hpp"
#include "common/json_field.hpp"
#include "common/npy.hpp"

namespace chor {

namespace fs = std::filesystem;
using nlohmann::json;

json skeleton_to_json(const Skeleton& s) {
  json j = {{"joints", s.names}, {"parents", s.parents}};
  j["rest_offsets"] = s.rest_offsets.empty() ? json(nullptr) : json(s.rest_offsets);
  return j;
}

Skeleton skeleton_from_json(const json& j, const std::string& file) {
  Skeleton s;
  s.names = json_field<std::vector<std::string>>(j, "joints", file);
  s.parents = json_field<std::vector<int>>(j, "parents", file);
  if (j.contains("rest_offsets") && !j["rest_offsets"].is_null())
    s.rest_offsets = json_field<std::vector<Vec3>>(j, "rest_offsets", file);
  try {
    s.validate();
  } catch (const std::logic_error& e) {
    throw InputError(file, 0, "skeleton", e.what());
  }
  return s;
}

json source_to_json(const ClipSource& s) {
  json j = {{"path", s.path}, {"format", s.format}, {"fps", s.fps}, {"declared_fps", s.declared_fps}};
  if (!s.partner_path.empty()) j["partner"] = s.partner_path;  // only a couple's source has one
  if (s.floor_shift_m) j["floor_shift_m"] = *s.floor_shift_m;   // only a recording stood on the floor
  return j;
}

ClipSource source_from_json(const json& j, const std::string& file) {
  if (j.is_null()) return {};
  ClipSource s{json_field<std::string>(j, "path", file), json_field<std::string>(j, "format", file),
               json_field<double>(j, "fps", file), j.value("declared_fps", 0.0)};
  if (j.contains("partner")) s.partner_path = json_value<std::string>(j["partner"], file, "source.partner");
  if (j.contains("floor_shift_m")) s.floor_shift_m = json_value<double>(j["floor_shift_m"], file, "source.floor_shift_m");
  return s;
}

void check_finite(const Clip& clip, const std::string& file) {
  for (std::size_t i = 0; i < clip.positions.size(); ++i)
    if (!std::isfinite(clip.positions[i])) {
      const std::size_t joint = (i / 3) % clip.joints(), frame = i / 3 / clip.joints();
      throw InputError(file, 0, fmt::format("frame {} joint {}", frame, clip.skeleton.names[joint]),
                       "position is NaN or infinite");
    }
}

void save_clip(const Clip& clip, const fs::path& dir) {
  clip.validate();
  fs::create_directories(dir);
  const std::vector<std::size_t> shape = {clip.frames(), clip.joints(), 3};
  write_file_atomic(dir / (clip.name + ".npy"), encode_npy(shape, clip.positions.data()));
  json j = {{"format", "chor.clip"}, {"version", 1}, {"name", clip.name},  {"fps", clip.fps},
            {"frames", clip.frames()}, {"units", "m"}, {"up", "y"},
            {"skeleton", skeleton_to_json(clip.skeleton)}, {"positions", clip.name + ".npy"},
            {"source", source_to_json(clip.source)}};
  j["confidence"] = nullptr;
  if (!clip.confidence.empty()) {
    const std::string conf = clip.name + ".confidence.npy";
    write_file_atomic(dir / conf, encode_npy({clip.frames(), clip.joints()}, clip.confidence.data()));
    j["confidence"] = conf;
  }
  write_file_atomic(dir / (clip.name + ".json"), j.dump(2) + "\n");
}

json read_json_file(const fs::path& path) {
  try {
    return json::parse(read_file(path));
  } catch (const json::parse_error& e) {
    throw InputError(path.string(), 0, "", fmt::format("not valid JSON: {}", e.what()));
  }
}

Clip load_clip(const fs::path& path) {
  fs::path json_path = path;
  if (path.extension() == ".npy") json_path = path.parent_path() / (path.stem().string() + ".json");
  const std::string file = json_path.string();
  const json j = read_json_file(json_path);
  if (json_field<std::string>(j, "format", file) != "chor.clip")
    throw InputError(file, 0, "format", "is not 'chor.clip'");
  Clip clip;
  clip.name = json_field<std::string>(j, "name", file);
  clip.fps = json_field<double>(j, "fps", file);
  if (!(clip.fps > 0) || !std::isfinite(clip.fps)) throw InputError(file, 0, "fps", "must be a positive number");
  clip.skeleton = skeleton_from_json(json_field<json>(j, "skeleton", file), file);
  clip.source = source_from_json(j.value("source", json(nullptr)), file);
  const fs::path npy = json_path.parent_path() / json_field<std::string>(j, "positions", file);
  auto positions = load_npy_f32(npy);
  if (positions.shape.size() != 3 || positions.shape[1] != clip.joints() || positions.shape[2] != 3)
    throw InputError(npy.string(), 0, "shape", fmt::format("expected (frames, {}, 3)", clip.joints()));
  clip.positions = std::move(positions.data);
  check_finite(clip, npy.string());
  if (j.contains("confidence") && !j["confidence"].is_null()) {
    const fs::path conf = json_path.parent_path() / json_field<std::string>(j, "confidence", file);
    auto c = load_npy_u8(conf);
    if (c.shape != std::vector<std::size_t>{clip.frames(), clip.joints()})
      throw InputError(conf.string(), 0, "shape", fmt::format("expected ({}, {})", clip.frames(), clip.joints()));
    for (std::size_t i = 0; i < c.data.size(); ++i)
      if (c.data[i] > static_cast<std::uint8_t>(Tracking::Tracked))
        throw InputError(conf.string(), 0, fmt::format("frame {} joint {}", i / clip.joints(), i % clip.joints()),
                         fmt::format("tracking state {} is not 0, 1 or 2", c.data[i]));
    clip.confidence = std::move(c.data);
  }
  return clip;
}

}  // namespace chor
