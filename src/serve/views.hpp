// What the studio sends the front end about motion: clips as JSON (positions
// in metres to 0.1 mm), skeletons, and which files in a data folder it can
// open. Used by the views, generation and sessions handlers alike. The
// read-only views themselves (status, file list, a clip) are ViewHandlers.
#pragma once
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "generate/generate.hpp"
#include "motion/clip.hpp"
#include "motion/import.hpp"
#include "serve/http.hpp"
#include "serve/paths.hpp"
#include "serve/routes.hpp"

namespace chor::serve {

nlohmann::json positions_json(const std::vector<float>& positions);
nlohmann::json skeleton_view(const Skeleton& s);
// {name, fps, frames, units: "m", skeleton, positions}
nlohmann::json clip_view(const Clip& c);
// A job's K clips: each clip_view with its "sampler_seed" (generate::variation_seed).
nlohmann::json variations_view(const std::vector<Clip>& clips, std::uint64_t seed);
// A clip_view back as a Clip on `skeleton` (the model's, whose joints it
// names): the frames a client saw, for export.
Clip clip_of_view(const nlohmann::json& view, const Skeleton& skeleton);

// "bvh", "csv", "clip", "corpus", or "" for a file the studio does not open.
std::string file_kind(const std::filesystem::path& p);

// A recording as the viewer shows it: its own skeleton and frames (a corpus's
// clip: as the corpus holds it). HttpError 400/404 for what it cannot open or
// for more than `max_frames`.
Clip read_viewed(const std::filesystem::path& file, std::optional<std::size_t> corpus_clip, const ImportOptions& options,
                 std::size_t max_frames);

// GET /api/status (the model, the data folders, the limits), GET /api/files
// (what the data folders hold that the studio opens, and the sessions), GET
// /api/clip (one recording as the viewer draws it).
class ViewHandlers {
 public:
  ViewHandlers(const DataFolders& data, const std::optional<model::Model>& model, const Limits& limits)
      : data_(data), model_(model), limits_(limits) {}
  void add_routes(RouteTable& table);

 private:
  Response get_status(const Request& request, const Captures& captures) const;
  Response get_files(const Request& request, const Captures& captures) const;
  Response get_clip(const Request& request, const Captures& captures) const;
  nlohmann::json status() const;
  nlohmann::json files() const;

  const DataFolders& data_;
  const std::optional<model::Model>& model_;
  const Limits& limits_;
};

}  // namespace chor::serve
