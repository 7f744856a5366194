// A small movement vocabulary (issue 32) the notation and composition tests share: 20 s of
// salsa, 10-frame phrases, codes of 4, 6 symbols; trained once a build (shared_fixture.hpp).
#pragma once
#include <filesystem>

#include "model/run_config.hpp"
#include "shared_fixture.hpp"
#include "test_util.hpp"
#include "tiny_run.hpp"
#include "train/trainer.hpp"

namespace chor::test {

inline const std::filesystem::path& vocabulary_run() {
  static const std::filesystem::path run = shared_fixture("notation-vocabulary", [](const std::filesystem::path& dir) {
    train::TrainConfig c = tiny_config();
    c.vocabulary = model::VocabularyShape{.latent = 4, .encoder_hidden = 12, .phrase_frames = 10,
                                          .kl_anneal_steps = 10, .symbols = 6};
    c.seq = 20;
    c.steps = 40;
    train::train(short_salsa_corpus(), "salsa", c, dir / "run", false, [](const train::StepReport&) {});
    return true;
  }) / "run";
  return run;
}

}  // namespace chor::test
