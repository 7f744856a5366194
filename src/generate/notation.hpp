// A recording notated as a score (issue 32, chor notate): its whole phrases,
// back to back from its first frame, each encoded by a vocabulary run's VAE
// encoder (its posterior mean) and named by the nearest symbol.
//   {"format": "chor.score", "fps": F, "phrase_frames": N, "model": RUN,
//    "phrases": [{"start": FRAME, "symbol": "M12", "z": [...], "distance": D, "confidence": C}, ...]}
// `start` is in frames at the score's fps (the model's). Confidence is
// 1 - d1 / d2 of the two nearest symbols' distances: 1 at a symbol's centroid,
// 0 halfway between two.
#pragma once
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "model/model.hpp"
#include "model/vocabulary_file.hpp"
#include "motion/clip.hpp"

namespace chor::generate {

struct ScorePhrase {
  long start = 0;
  std::string symbol;
  std::vector<float> z;
  double distance = 0, confidence = 0;
};

struct Score {
  double fps = 0;
  int phrase_frames = 0;
  std::string model;
  std::vector<ScorePhrase> phrases;
};
nlohmann::json to_json(const Score& score);
// One line a phrase: its time (s), symbol and confidence.
std::string score_text(const Score& score);

// ParameterError naming --model and the verb that dances it unless `model` is a vocabulary; `verb` is what it was
// given to ("notate").
void require_vocabulary(const model::Model& model, const std::string& verb);

// ParameterError naming --model unless `model` is a vocabulary; InputError naming
// the recording when it is shorter than one phrase. `recording` is on the model's
// skeleton and rate (read_prime).
Score notate(const model::Model& model, const model::Vocabulary& vocabulary, const Clip& recording);

}  // namespace chor::generate
