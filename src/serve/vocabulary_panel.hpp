// The studio's movement vocabulary (issue 32; chor studio --vocabulary RUN):
// its symbols for the palette, a recording's score for the strip under the
// timeline, and a score danced back as a job, from a symbol's prototype or
// from the end of a recording ("continue in the style of this symbol").
//
//   GET  /api/vocabulary   {model, fps, phrase_frames, latent, parents, symbols: [{name, count, frequency,
//                           spread, poses: [[joints * 3] x kPalettePoses]}]}  (409 without a vocabulary)
//   POST /api/notate       {recording: {path, [clip], [begin], [end], [fps], [units]}} -> chor.score JSON
//   POST /api/compose      {score: "M01 M03" | ["M01", ...] | a chor.score, [from: "codes"|"symbols"],
//                           [join_seconds], [prime: {path, ...}], seed, variations, sampling as /api/generate}
//                           -> a job whose result is {kind: "composition", symbols, variations}
#pragma once
#include <optional>

#include "model/model.hpp"
#include "model/vocabulary_file.hpp"
#include "serve/generation.hpp"
#include "serve/http.hpp"
#include "serve/jobs.hpp"
#include "serve/paths.hpp"
#include "serve/routes.hpp"

namespace chor::serve {

// Poses of each symbol's prototype the palette draws (its first and last among them).
constexpr int kPalettePoses = 5;
// Phrases a composition may hold: 10 minutes of 1-s phrases.
constexpr std::size_t kMaxScorePhrases = 600;

// A vocabulary run as the studio holds it: its model (the VAE) and its symbols.
struct StudioVocabulary {
  std::optional<model::Model> model;  // none: the studio has no vocabulary
  model::Vocabulary symbols;
};
// The run's model and symbols (InputError when unreadable, ParameterError for a run of another kind); none for an
// empty path.
StudioVocabulary load_studio_vocabulary(const std::filesystem::path& run, const std::string& checkpoint);

class VocabularyHandlers {
 public:
  VocabularyHandlers(const DataFolders& data, const StudioVocabulary& vocabulary, const Limits& limits, Jobs& jobs)
      : vocabulary_(vocabulary), primes_(data, vocabulary.model, limits), limits_(limits), jobs_(jobs) {}
  void add_routes(RouteTable& table);

 private:
  Response get_vocabulary(const Request& r, const Captures& c) const;
  Response post_notate(const Request& r, const Captures& c) const;
  Response post_compose(const Request& r, const Captures& c);
  const StudioVocabulary& need() const;  // 409 without a vocabulary

  const StudioVocabulary& vocabulary_;
  const PrimeReader primes_;  // phrases put on the vocabulary's skeleton and rate
  const Limits& limits_;
  Jobs& jobs_;
};

}  // namespace chor::serve
