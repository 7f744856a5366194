// The start of a data-parallel job: every rank has read the same corpus, and
// every rank trains with rank 0's configuration. In a job of one process both
// are no-ops, so the CLI calls them the same way however it was started.
#pragma once
#include <cstdint>
#include <string>

#include "motion/corpus.hpp"
#include "train/collective.hpp"
#include "train/train_config.hpp"

namespace chor::train {

// What tells two copies of a corpus apart: its clips' names and sizes and its normalization.
std::uint64_t corpus_fingerprint(const Corpus& corpus);

// InputError naming `path` on the ranks whose corpus is not rank 0's
// (PeerFailed on the others).
void require_rank0s_corpus(Collective& job, const Corpus& corpus, const std::string& path);

// Rank 0's `config` on every rank (each other rank's is ignored).
TrainConfig rank0s_config(Collective& job, const TrainConfig& config);

}  // namespace chor::train
