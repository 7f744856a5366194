// A movement vocabulary drawn as a sheet (issue 32, chor render --vocabulary):
// one cell a symbol, most frequent first, each a strip of its prototype
// phrase's poses from left to right under its name, share and spread, so that
// a choreographer reads the vocabulary as a page of movements.
#pragma once
#include <filesystem>

#include "model/vocabulary_file.hpp"
#include "motion/skeleton.hpp"

namespace chor::render {

struct VocabularySheet {
  int poses = 5;                           // evenly spaced frames of each prototype, its first and last included
  int pose_width = 96, pose_height = 150;  // pixels a pose
};

// The sheet as a PNG. InputError naming RUN/vocabulary.json when it holds no prototype phrases on `skeleton`
// (a run before them); ParameterError for fewer than 2 or more than 12 poses, or poses under 32 pixels.
void write_vocabulary_sheet(const std::filesystem::path& out, const model::Vocabulary& vocabulary,
                            const std::filesystem::path& run, const Skeleton& skeleton, const VocabularySheet& sheet);

}  // namespace chor::render
