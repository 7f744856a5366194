// A movement vocabulary trained as any run is (issue 32): chor train
// --vocabulary writes a run of kind "vocabulary" whose weights hold the VAE's
// encoder beside its decoder, its loss falls, KL's weight is annealed, a
// resumed run is the run, and metrics.json says whether the decoder uses its codes.
#include <cmath>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/errors.hpp"
#include "generate/generate.hpp"
#include "model/model.hpp"
#include "motion/clip_store.hpp"
#include "test_util.hpp"
#include "tiny_run.hpp"
#include "train/trainer.hpp"

namespace chor::train {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// 10-frame phrases, two a window, on 20 s of real salsa (its last fifth held out).
TrainConfig vocabulary_config(long steps) {
  TrainConfig c = test::tiny_config();
  c.vocabulary = model::VocabularyShape{.latent = 4, .encoder_hidden = 12, .phrase_frames = 10, .beta = 1,
                                        .free_bits = 0.1, .kl_anneal_steps = 20};
  c.seq = 20;
  c.batch = 4;
  c.steps = steps;
  c.val_every = 10;
  c.checkpoint_every = 10;
  c.log_every = 1;
  c.val_windows = 8;
  return c;
}

std::vector<json> log_of(const fs::path& run) {
  std::ifstream in(run / "log.jsonl");
  std::vector<json> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(json::parse(line));
  return lines;
}

void quiet(const StepReport&) {}

TEST(VocabularyTraining, ARunOfKindVocabularyLearnsAndSaysWhetherItsDecoderUsesTheCodes) {
  test::TempDir tmp;
  const fs::path run = tmp.path / "vocabulary";
  train(test::short_salsa_corpus(), "salsa", vocabulary_config(60), run, false, quiet);
  const json config = read_json_file(run / "config.json");
  EXPECT_EQ(config.at("kind"), "vocabulary");
  EXPECT_EQ(config.at("train").at("vocabulary").at("phrase_frames"), 10);
  EXPECT_EQ(config.at("train").at("vocabulary").at("latent"), 4);
  // The weights hold the encoder and the posterior beside the decoder.
  const model::LoadedModel loaded = model::load_model(run);
  const nn::VaeLayout vae = nn::make_vae_layout(model::vae_config(vocabulary_config(1).model, *vocabulary_config(1).vocabulary));
  EXPECT_EQ(loaded.params.size(), vae.parameters);
  EXPECT_GT(vae.parameters, vae.decoder.parameters);
  // The loss falls; KL's weight rises from 0 to beta over the first 20 steps, then holds.
  const std::vector<json> log = log_of(run);
  ASSERT_EQ(log.size(), 60u);
  EXPECT_NEAR(log[0].at("beta").get<double>(), 1.0 / 20, 1e-12);
  EXPECT_NEAR(log[9].at("beta").get<double>(), 0.5, 1e-12);
  EXPECT_EQ(log[59].at("beta").get<double>(), 1.0);
  double first = 0, last = 0;
  for (int i = 0; i < 10; ++i) first += log[i].at("loss").get<double>(), last += log[50 + i].at("loss").get<double>();
  EXPECT_LT(last, first) << "the mean loss of the last 10 steps is not below the first 10's";
  EXPECT_TRUE(log[59].contains("kl") && log[59].contains("val_kl"));
  // metrics.json: the held-out NLL with each phrase's own code, another's and none, KL and the active units.
  const json m = read_json_file(run / "metrics.json").at("vocabulary");
  for (const char* key : {"val_nll", "val_nll_shuffled_z", "val_nll_zero_z", "val_kl_per_phrase"})
    EXPECT_TRUE(m.at(key).is_number() && std::isfinite(m.at(key).get<double>())) << key;
  EXPECT_GT(m.at("phrases").get<int>(), 0);
  EXPECT_GE(m.at("active_units").get<int>(), 0);
  EXPECT_LE(m.at("active_units").get<int>(), 4);
}

TEST(VocabularyTraining, AResumedRunEndsWithTheWeightsOfOneRun) {
  test::TempDir tmp;
  train(test::short_salsa_corpus(), "salsa", vocabulary_config(30), tmp.path / "one", false, quiet);
  train(test::short_salsa_corpus(), "salsa", vocabulary_config(20), tmp.path / "two", false, quiet);
  train(test::short_salsa_corpus(), "salsa", vocabulary_config(30), tmp.path / "two", true, quiet);
  EXPECT_EQ(model::load_model(tmp.path / "one", "latest").params, model::load_model(tmp.path / "two", "latest").params);
  // Every logged figure but the clock's.
  auto figures = [](std::vector<json> log) {
    for (json& line : log) line.erase("elapsed_s"), line.erase("frames_per_s");
    return log;
  };
  EXPECT_EQ(figures(log_of(tmp.path / "one")), figures(log_of(tmp.path / "two")));
}

TEST(VocabularyTraining, WhatAVocabularyCannotTrainWithIsRefusedNamingTheFlag) {
  auto refused = [](TrainConfig c, const std::string& flag) {
    try {
      c.validate();
      ADD_FAILURE() << "taken: " << flag;
    } catch (const ParameterError& e) {
      EXPECT_EQ(std::string(e.what()).rfind(flag + ":", 0), 0u) << e.what();
    }
  };
  TrainConfig c = vocabulary_config(10);
  c.seq = 25;
  refused(c, "--seq");
  c = vocabulary_config(10);
  c.tbptt = true;
  refused(c, "--tbptt");
  c = vocabulary_config(10);
  c.model.layers = 2;
  c.dropout = 0.1;
  refused(c, "--dropout");
  c = vocabulary_config(10);
  c.partner = model::PartnerRoles{};
  refused(c, "--vocabulary");
  c = vocabulary_config(10);
  c.vocabulary->phrase_frames = 1;
  c.seq = 20;
  refused(c, "--phrase-seconds");
  c = vocabulary_config(10);
  c.vocabulary->free_bits = -1;
  refused(c, "--free-bits");
}

// The default model's recipe for long generation, on a vocabulary's decoder: fine-tuned from a vocabulary
// (--init) with auto-conditioning and input noise, it starts from that run's weights, trains and resumes exactly.
TEST(VocabularyTraining, FineTunesAVocabularyWithAutoConditioningAndNoiseAndResumesExactly) {
  test::TempDir tmp;
  const Corpus& corpus = test::short_salsa_corpus();
  train(corpus, "salsa", vocabulary_config(10), tmp.path / "base", false, quiet);
  TrainConfig tune = vocabulary_config(16);
  tune.init = (tmp.path / "base").string();
  tune.auto_condition = 3;
  tune.input_noise = 0.05;
  tune.vocabulary->kl_anneal_steps = 0;
  TrainConfig plain = tune;
  plain.auto_condition = 0;
  plain.input_noise = 0;
  plain.steps = 1;
  tune.validate();
  train(corpus, "salsa", tune, tmp.path / "tuned", false, quiet);
  train(corpus, "salsa", plain, tmp.path / "plain", false, quiet);
  TrainConfig half = tune;
  half.steps = 8;
  train(corpus, "salsa", half, tmp.path / "resumed", false, quiet);
  train(corpus, "salsa", tune, tmp.path / "resumed", true, quiet);
  EXPECT_EQ(model::load_model(tmp.path / "tuned", "latest").params,
            model::load_model(tmp.path / "resumed", "latest").params);
  // Its first step read other frames than the plain fine-tuning's; that one started from the base run's weights,
  // below a fresh run's first loss.
  train(corpus, "salsa", vocabulary_config(1), tmp.path / "fresh", false, quiet);
  const double tuned = log_of(tmp.path / "tuned")[0].at("loss").get<double>(),
               from_base = log_of(tmp.path / "plain")[0].at("loss").get<double>(),
               fresh = log_of(tmp.path / "fresh")[0].at("loss").get<double>();
  EXPECT_NE(tuned, from_base) << "the decoder read its window as it is";
  EXPECT_LT(from_base, fresh) << "--init did not start from the base run";
  for (const json& line : log_of(tmp.path / "tuned")) EXPECT_TRUE(std::isfinite(line.at("loss").get<double>()));
  // A vocabulary fine-tunes only a vocabulary of its shape.
  TrainConfig other = tune;
  other.vocabulary->latent = 5;
  try {
    train(corpus, "salsa", other, tmp.path / "other", false, quiet);
    ADD_FAILURE() << "fine-tuned a vocabulary of another latent size";
  } catch (const ParameterError& e) {
    EXPECT_NE(std::string(e.what()).find("latent"), std::string::npos) << e.what();
  }
}

TEST(VocabularyTraining, GenerationRefusesAVocabularyNamingIt) {
  test::TempDir tmp;
  const fs::path run = tmp.path / "vocabulary";
  train(test::short_salsa_corpus(), "salsa", vocabulary_config(2), run, false, quiet);
  const model::Model m = model::load_run(run);
  ASSERT_TRUE(m.vocabulary);
  EXPECT_EQ(m.vocabulary->phrase_frames, 10);
  const Clip prime = slice_frames(test::short_salsa_corpus().clips[0].clip, 0, 30);
  try {
    generate::Generator g(m, prime, generate::Settings{});
    ADD_FAILURE() << "a vocabulary generated";
  } catch (const ParameterError& e) {
    EXPECT_NE(std::string(e.what()).find("movement vocabulary"), std::string::npos) << e.what();
  }
}

TEST(VocabularyTraining, TheCliTrainsOneWithPhrasesOfTheSecondsAsked) {
  test::TempDir tmp;
  const fs::path corpus = tmp.path / "corpus", run = tmp.path / "run";
  save_corpus(test::short_salsa_corpus(), corpus, false);
  const auto r = test::run_chor("train " + corpus.string() + " -o " + run.string() +
                                " --vocabulary --phrase-seconds 0.5 --latent 3 --encoder-hidden 8 --hidden 16 --layers 1 "
                                "--mixtures 2 --batch 4 --steps 4 --val-every 2");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("another phrase's code"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("latent values active"), std::string::npos) << r.output;
  const json v = read_json_file(run / "config.json").at("train");
  EXPECT_EQ(v.at("vocabulary").at("phrase_frames"), 15);  // 0.5 s at 30 fps
  EXPECT_EQ(v.at("seq"), 60);                            // four phrases a window unless --seq says
  const auto bad = test::run_chor("train " + corpus.string() + " -o " + (tmp.path / "bad").string() +
                                  " --vocabulary --phrase-seconds 0.5 --seq 50 --steps 2");
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
  EXPECT_NE(bad.output.find("--seq: 50 frames is not a whole number of 15-frame phrases"), std::string::npos)
      << bad.output;
}

}  // namespace
}  // namespace chor::train
