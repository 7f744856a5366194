// A vocabulary run's symbols (issue 32): every training clip cut into whole
// phrases, each phrase's posterior mean, and k-means over those codes (k-means++
// seeding, Lloyd's iterations), each cluster a symbol named M00, M01, ... by how
// many phrases it holds, most first (model/vocabulary_file.hpp).
#pragma once
#include <cstdint>
#include <vector>

#include "model/vocabulary_file.hpp"
#include "motion/corpus.hpp"
#include "nn/vae.hpp"
#include "train/windows.hpp"

namespace chor::train {

struct PhraseCodes {
  int latent = 0;
  std::vector<float> z;                  // [phrases, latent]
  std::vector<model::PhraseRef> phrases;  // where each comes from
};

// The whole phrases of each sequence, back to back from its first frame, and their codes.
PhraseCodes phrase_codes(const nn::VaeLayout& layout, const std::vector<float>& params, const Sequences& seqs,
                         int batch);

// K = min(symbols, phrases) clusters of the codes, from `seed`.
model::Vocabulary learn_symbols(const PhraseCodes& codes, int symbols, std::uint64_t seed, double fps,
                                int phrase_frames);

// Each symbol's prototype phrase's positions (Symbol::phrase) from the corpus its codes came from.
// std::invalid_argument when a prototype is not a training clip's.
void add_prototype_phrases(const Corpus& corpus, model::Vocabulary& vocabulary);

}  // namespace chor::train
