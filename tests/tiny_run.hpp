// A tiny model trained briefly (well under a second): the verbs that load a
// run (generate, eval) need a real run folder, not good dance.
#pragma once
#include <filesystem>

#include "motion/corpus.hpp"
#include "train/trainer.hpp"

namespace chor::test {

inline nn::ModelConfig tiny_model() { return {.input = 75, .hidden = 16, .layers = 2, .mixtures = 3}; }

inline std::filesystem::path train_tiny_model(const Corpus& corpus, const std::filesystem::path& run,
                                              const nn::ModelConfig& model = tiny_model()) {
  train::TrainConfig c;
  c.model = model;
  c.seq = 16;
  c.batch = 4;
  c.steps = 20;
  c.val_every = 10;
  c.val_windows = 4;
  train::train(corpus, "corpus", c, run, false, [](const train::StepReport&) {});
  return run;
}

}  // namespace chor::test
