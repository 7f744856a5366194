// Tables the verbs print for people.
#pragma once
#include "motion/clip.hpp"
#include "motion/corpus.hpp"

namespace chor::cli {

void print_corpus_summary(const Corpus& corpus);
void print_skeleton(const Skeleton& skeleton);
void print_bounding_box(const BoundingBox& box);

}  // namespace chor::cli
