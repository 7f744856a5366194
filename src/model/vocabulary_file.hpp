// A vocabulary run's symbols (issue 32), run/vocabulary.json: the training
// phrases' posterior means clustered into K symbols, each with a readable
// name, its centroid code, how many training phrases it holds, their spread
// about it and the phrase nearest it (its prototype). chor train writes it at
// the end of a vocabulary run; chor vocab prints it, chor notate reads with it.
//   {"format": "chor.vocabulary", "version": 1, "fps", "phrase_frames", "latent", "phrases",
//    "symbols": [{"name": "M00", "centroid": [Z floats], "count", "frequency", "spread",
//                 "prototype": {"clip", "start"}}, ...],
//    "prototypes": "vocabulary.npy"}
// vocabulary.npy: float32 [symbols, phrase_frames, joints, 3], each symbol's
// prototype phrase in metres as the corpus held it (on its floor), which the
// sheet draws and chor compose starts from; absent in runs before it.
#pragma once
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "motion/clip.hpp"

namespace chor::model {

struct PhraseRef {
  std::string clip;  // a training clip's name
  long start = 0;    // its first frame, at the run's rate
};

struct Symbol {
  std::string name;
  std::vector<float> centroid;  // [latent]
  long count = 0;               // training phrases nearest it
  double spread = 0;            // their RMS distance to the centroid
  PhraseRef prototype;          // the training phrase nearest the centroid
  std::vector<float> phrase;    // [phrase_frames, joints, 3] its positions (vocabulary.npy); empty before it
};

struct Vocabulary {
  double fps = 0;
  int phrase_frames = 0, latent = 0;
  long phrases = 0;  // training phrases clustered
  std::vector<Symbol> symbols;
  int joints = 0;  // of the prototype phrases; 0 without them
  // The symbol named `name`, or null.
  const Symbol* find(const std::string& name) const;
  // The nearest symbol to z [latent] and the two nearest distances (the second infinite with one symbol).
  std::size_t nearest(const float* z, double& distance, double& second) const;
};

nlohmann::json to_json(const Vocabulary& v);
Vocabulary vocabulary_file_from_json(const nlohmann::json& j, const std::string& file);
// Symbol k's prototype phrase as a clip on `skeleton` at the vocabulary's rate, named by the symbol
// (empty when the run has no prototypes).
Clip prototype_clip(const Vocabulary& vocabulary, std::size_t k, const Skeleton& skeleton);

// RUN/vocabulary.json and its prototypes; InputError naming the file (missing: not a vocabulary run, or
// one trained before symbols; a prototypes array of another shape).
Vocabulary load_vocabulary(const std::filesystem::path& run);
// Both files into RUN (vocabulary.npy first, each written atomically), the prototypes where the symbols have them.
void save_vocabulary(const std::filesystem::path& run, const Vocabulary& vocabulary);

}  // namespace chor::model
