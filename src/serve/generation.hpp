// What a generation request names, and the generate job. A request's phrase
// (a prime, a leader, a session's phrase) is read by a PrimeReader: a file in
// the data folders or a corpus's clip, its frames, rate and BVH length unit,
// put on the model's skeleton and rate. Its sampling settings are the verbs'
// defaults (read_settings), its optional OSC output an OscPlayback. Sessions
// (sessions.hpp) read their phrases and settings here too.
#pragma once
#include <cstddef>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "generate/generate.hpp"
#include "serve/http.hpp"
#include "serve/jobs.hpp"
#include "serve/paths.hpp"
#include "serve/routes.hpp"

namespace chor::generate {
class OscSender;
}

namespace chor::serve {

// The model, or HttpError 409 when the studio was started without one.
const model::Model& need_model(const std::optional<model::Model>& model);

// A phrase a request names: a file (or a corpus's clip), its frames, its
// rate (as --fps-in) and its BVH length unit (the library's default: cm).
struct Prime {
  std::filesystem::path file;
  std::optional<std::size_t> corpus_clip;
  generate::FrameRange range;
  std::vector<std::string> fps_in;
  std::string units;
  std::string field = "prime";  // the body's field it came from, for errors
  generate::PhraseSource source() const { return {file, range, fps_in, units, {}}; }
};

class PrimeReader {
 public:
  PrimeReader(const DataFolders& data, const std::optional<model::Model>& model, const Limits& limits)
      : data_(data), model_(model), limits_(limits) {}

  // {path, [clip], [begin], [end], [fps], [units]}; a session's phrase is a
  // file only. `name` is the body's field (prime, leader, start) the errors name.
  Prime read_spec(const nlohmann::json& spec, bool file_only, const char* name = "prime") const;
  // Its frames on the model's skeleton and rate (409 without a model).
  Clip read_clip(const Prime& prime) const;

 private:
  const DataFolders& data_;
  const std::optional<model::Model>& model_;
  const Limits& limits_;
};

// A request's sampling and frame settings (the verbs' defaults), within `limits`.
generate::Settings read_settings(const nlohmann::json& body, const Limits& limits);

// A job's optional OSC output (the request's "osc": HOST:PORT): once generated,
// the first variation plays at the model's rate; the job runs, and can be
// cancelled, until it has played. Generation is the first half of its
// progress, the playback the second.
struct OscPlayback {
  std::shared_ptr<generate::OscSender> sender;  // none: no playback
  JobProgress generating(const JobProgress& progress) const;
  void play(const Clip& clip, double fps, const JobProgress& progress) const;
};
// A bad target is a 400 naming the field, before any job starts.
OscPlayback read_osc(const nlohmann::json& body);

// POST /api/generate: a solo model continues the body's `prime`, a partner
// model dances with its `leader` (partners.cpp); either way a job.
class GenerationHandlers {
 public:
  GenerationHandlers(const PrimeReader& primes, const std::optional<model::Model>& model, const Limits& limits,
                     Jobs& jobs)
      : primes_(primes), model_(model), limits_(limits), jobs_(jobs) {}
  void add_routes(RouteTable& table);

 private:
  Response post_generate(const Request& request, const Captures& captures);

  // A partner model's generation (partners.cpp): prime for a solo model, leader for a partner.
  void check_generation_kind(const nlohmann::json& body) const;
  Clip read_leader(const Prime& prime) const;
  Clip read_partner_start(const nlohmann::json& body, const Clip& leader) const;
  Response generate_partners(const nlohmann::json& body, const generate::Settings& settings, const OscPlayback& osc);

  const PrimeReader& primes_;
  const std::optional<model::Model>& model_;
  const Limits& limits_;
  Jobs& jobs_;
};

}  // namespace chor::serve
