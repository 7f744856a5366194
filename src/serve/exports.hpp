// What the choreographer takes away: a session's piece as BVH or MP4, and a
// finished partner job's dancer as BVH.
#pragma once
#include <filesystem>
#include <optional>
#include <string>
#include <utility>

#include "generate/generate.hpp"
#include "render/scene.hpp"
#include "serve/http.hpp"
#include "serve/jobs.hpp"
#include "serve/routes.hpp"

namespace chor::serve {

// POST /api/sessions/{name}/render (the MP4, as a job) and GET /api/export
// (?session=NAME[&format=bvh|mp4][&output=][&units=], or a partner job's
// ?job=ID[&dancer=][&units=]).
class ExportHandlers {
 public:
  ExportHandlers(std::filesystem::path sessions, const std::optional<model::Model>& model, const Limits& limits,
                 Jobs& jobs)
      : sessions_(std::move(sessions)), model_(model), limits_(limits), jobs_(jobs) {}
  void add_routes(RouteTable& table);

 private:
  Response render_session(const Request& request, const Captures& captures);
  Response export_session(const Request& request, const Captures& captures);
  Response export_partner(const Request& request) const;
  Response export_video(const std::string& name, const std::filesystem::path& dir) const;
  render::Scene video_scene(const std::string& name, const std::filesystem::path& dir) const;

  const std::filesystem::path sessions_;
  const std::optional<model::Model>& model_;
  const Limits& limits_;
  Jobs& jobs_;
};

}  // namespace chor::serve
