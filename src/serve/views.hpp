// What the studio sends the front end about motion: clips as JSON (positions
// in metres to 0.1 mm), skeletons, and which files in a data folder it can
// open. Used by the views, generation and sessions handlers alike.
#pragma once
#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "motion/clip.hpp"
#include "motion/import.hpp"

namespace chor::serve {

nlohmann::json positions_json(const std::vector<float>& positions);
nlohmann::json skeleton_view(const Skeleton& s);
// {name, fps, frames, units: "m", skeleton, positions}
nlohmann::json clip_view(const Clip& c);

// "bvh", "csv", "clip", "corpus", or "" for a file the studio does not open.
std::string file_kind(const std::filesystem::path& p);

// A recording as the viewer shows it: its own skeleton and frames (a corpus's
// clip: as the corpus holds it). HttpError 400/404 for what it cannot open or
// for more than `max_frames`.
Clip read_viewed(const std::filesystem::path& file, std::optional<std::size_t> corpus_clip, const ImportOptions& options,
                 std::size_t max_frames);

}  // namespace chor::serve
