// Clips on disk in an open format numpy reads alone: NAME.npy holds the
// positions (frames x joints x 3, float32, metres), NAME.json beside it the
// skeleton, rate and source, NAME.confidence.npy (uint8) the tracking states.
// The JSON is written last, so a clip whose JSON exists is complete.
#pragma once
#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "motion/clip.hpp"

namespace chor {

nlohmann::json skeleton_to_json(const Skeleton& skeleton);
// `file` names the JSON file in errors.
Skeleton skeleton_from_json(const nlohmann::json& j, const std::string& file);

nlohmann::json source_to_json(const ClipSource& source);
ClipSource source_from_json(const nlohmann::json& j, const std::string& file);

// Checks that every position is finite; throws InputError naming the file, frame and joint.
void check_finite(const Clip& clip, const std::string& file);

// Writes `dir/NAME.npy`, `dir/NAME.json` (and the confidence array if any).
void save_clip(const Clip& clip, const std::filesystem::path& dir);
// Reads a clip from its .json or .npy path.
Clip load_clip(const std::filesystem::path& path);

// Reads a JSON file, with errors that name it.
nlohmann::json read_json_file(const std::filesystem::path& path);

}  // namespace chor
