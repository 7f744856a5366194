// chor studio's request handling, without sockets: a Studio holds the model,
// the data folders it may read (and write sessions into) and the background
// jobs, and answers parsed requests with JSON (or file) responses. The HTTP
// wiring is in server.hpp; everything a client can send is checked by the
// handlers: paths (relative to a data folder, no "..", nothing that resolves
// outside: paths.hpp), numbers (ranges with upper bounds) and JSON bodies
// (malformed: 400: fields.hpp), BVH length units (m, cm, mm, in, ft).
//
// The endpoints are small handler objects, one a concern, each made from
// only what it needs (and the limits) and adding its own routes to the table:
//
//   ViewHandlers        status, file list, a clip     data folders, model       views.hpp
//   GenerationHandlers  the generate / partner job    primes, model, jobs       generation.hpp
//   JobHandlers         list, status, cancel          jobs                      jobs.hpp
//   SessionHandlers     sessions and their changes    sessions, primes, model,  sessions.hpp
//                                                     jobs; the session locks
//   ExportHandlers      BVH and MP4 (a render job)    sessions, model, jobs     exports.hpp
//   VocabularyHandlers  palette, scores, compose      the vocabulary, jobs      vocabulary_panel.hpp
//   Assets              the front end's files         the assets folder         paths.hpp
//
// Studio only builds them and dispatches.
#pragma once
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "generate/generate.hpp"
#include "serve/exports.hpp"
#include "serve/generation.hpp"
#include "serve/http.hpp"
#include "serve/jobs.hpp"
#include "serve/live_panel.hpp"
#include "serve/paths.hpp"
#include "serve/routes.hpp"
#include "serve/sessions.hpp"
#include "serve/views.hpp"
#include "serve/vocabulary_panel.hpp"

namespace chor::serve {

struct StudioConfig {
  std::filesystem::path model;              // a run folder; empty: viewing only, no generation
  std::string checkpoint = "best";
  std::filesystem::path vocabulary;         // a vocabulary run (chor train --vocabulary); empty: none
  std::vector<std::filesystem::path> data;  // the folders the client sees; sessions go in data[0]/sessions
  std::filesystem::path assets;             // index.html, app.js, view.js, style.css, node_modules/three
  Limits limits;
};

class Studio {
 public:
  // Makes the data folders and data[0]/sessions, loads the model and the
  // vocabulary (InputError when unreadable, ParameterError for a vocabulary run of another kind).
  explicit Studio(StudioConfig config);
  ~Studio();
  Studio(const Studio&) = delete;
  Studio& operator=(const Studio&) = delete;

  // Every answer, errors included ({"error": message} with 400, 404, 405 (with
  // Allow), 409, 413, 503 or 500); never throws.
  Response handle(const Request& request);

  // A client's path "LABEL/rel/path" to its file (DataFolders::resolve).
  std::filesystem::path resolve(const std::string& client_path) const { return data_.resolve(client_path); }
  // The names the client knows the data folders by (their folder names, made unique).
  std::vector<std::string> data_labels() const { return data_.labels(); }
  std::filesystem::path sessions_folder() const { return data_.sessions(); }
  const std::optional<model::Model>& model() const { return model_; }
  const StudioVocabulary& vocabulary() const { return vocabulary_; }
  const Limits& limits() const { return config_.limits; }
  Jobs& jobs() { return jobs_; }
  // The Live panel's work, whose moments the server streams (GET /api/live/events).
  LiveHandlers& live() { return live_; }

 private:
  Response route(const Request& request) const;

  // The state, made in this order (a throw leaves nothing running) and only
  // read once made, apart from the jobs.
  const StudioConfig config_;
  const DataFolders data_;
  const std::optional<model::Model> model_;
  const StudioVocabulary vocabulary_;
  Jobs jobs_;  // its worker runs the handlers' jobs: ~Studio stops it before anything goes

  // The handlers, each given only what it needs.
  const PrimeReader primes_;
  Assets assets_;
  ViewHandlers views_;
  GenerationHandlers generation_;
  JobHandlers job_handlers_;
  SessionHandlers sessions_;
  ExportHandlers exports_;
  LiveHandlers live_;  // after the model: its work stops before the model goes
  VocabularyHandlers vocabulary_handlers_;

  RouteTable api_routes_;    // paths under /api/
  RouteTable asset_routes_;  // every other path: the front end
};

}  // namespace chor::serve
