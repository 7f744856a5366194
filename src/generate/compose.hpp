// A score danced back (issue 32, chor compose): a vocabulary run's decoder
// dances each phrase from its code, the score's own (a notated recording's)
// or its symbol's centroid, phrase after phrase in one pass, so that each
// starts from the state the one before left and joins it without a seam; the
// codes are blended across each join (ComposeOptions::join_seconds).
//
// The decoder learnt from windows that start from rest on one frame of
// context, and a composition starts so: from the first symbol's prototype
// phrase's first frame (model::Symbol::phrase), or the last frame of a
// phrase the artist gives.
#pragma once
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "generate/generate.hpp"
#include "generate/notation.hpp"
#include "generate/settings.hpp"
#include "model/model.hpp"
#include "model/vocabulary_file.hpp"
#include "motion/clip.hpp"

namespace chor::generate {

// A score written by hand: symbol names between spaces, commas or new lines
// ("M12 M03 M03 M07"), each phrase without a code. InputError naming `where`
// when it holds none.
Score score_from_text(const std::string& text, const std::string& where);
// chor.score JSON as notate writes it (notation.hpp); `z` and `distance` may
// be absent. InputError naming `file` and the field.
Score score_from_json(const nlohmann::json& j, const std::string& file);
// A score given as a file (JSON when it parses as an object, else text) or as the text itself.
Score read_score(const std::string& file_or_text);

struct ComposeOptions {
  bool from_symbols = false;  // every phrase from its symbol's centroid, its own code or not
  double join_seconds = 0.2;  // codes blended over this much of each join (0: switched at it), at most a phrase
};

// What each phrase is danced from, [phrases, latent]. InputError naming
// `where` and the symbol for a symbol the vocabulary lacks, or a code of
// another width; a score at another phrase length or rate than the vocabulary's.
ScoreCodes score_codes(const Score& score, const model::Vocabulary& vocabulary, const ComposeOptions& options,
                       const std::string& where);

// The frame a composition starts from: the first phrase's symbol's prototype's first, on the model's
// skeleton. InputError naming RUN/vocabulary.json for a vocabulary without prototypes (give --prime).
Clip composition_start(const model::Model& model, const model::Vocabulary& vocabulary, const Score& score);

// settings.variations clips dancing the score (named NAME1 ... NAMEK), each phrase_frames x phrases long,
// starting after `start`'s last frame (which they do not hold). ParameterError naming --model for a solo or
// partner model; settings.frames and include_prime are not read.
std::vector<Clip> compose(const model::Model& model, const ScoreCodes& codes, const Clip& start,
                          const Settings& settings, const std::string& name, const Progress& progress = {});

}  // namespace chor::generate
