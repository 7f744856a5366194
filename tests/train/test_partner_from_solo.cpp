// A partner model started from a solo dancer (chor train --partner --init
// SOLO_RUN): it first dances exactly as the solo model does, reads its own
// values as the solo run did, resumes without the solo run, and fine-tunes again.
#include <random>

#include <gtest/gtest.h>

#include "motion/clip_store.hpp"
#include "train/partner_frames.hpp"
#include "train/starting_point.hpp"
#include "train/trainer.hpp"
#include "salsa_couples.hpp"
#include "tiny_run.hpp"

namespace chor::train {
namespace {

namespace fs = std::filesystem;

constexpr nn::ModelConfig kSolo{.input = 75, .hidden = 32, .layers = 2, .mixtures = 3};

TEST(PartnerFromSolo, ThePartnerStartsAsTheSoloModelWhateverItsLeaderDoes) {
  nn::ModelConfig partner_config = kSolo;
  partner_config.condition = 75;
  const nn::ModelLayout solo = nn::make_layout(kSolo), partner = nn::make_layout(partner_config);
  std::vector<float> solo_params;
  nn::init_parameters(solo, 3, solo_params);
  const std::vector<float> params = partner_from_solo(partner, solo, solo_params);
  ASSERT_EQ(params.size(), partner.parameters);
  const int T = 6, B = 2;
  std::mt19937 rng(5);
  std::normal_distribution<float> normal;
  std::vector<float> own(static_cast<std::size_t>(T) * B * 75), both(static_cast<std::size_t>(T) * B * 150);
  for (std::size_t i = 0; i < own.size(); ++i) {
    own[i] = normal(rng);
    both[(i / 75) * 150 + i % 75] = own[i];
  }
  for (std::size_t i = 0; i < both.size(); ++i)
    if (i % 150 >= 75) both[i] = 3 * normal(rng);  // a leader the solo model never saw
  nn::ModelWorkspace<float> ws_solo, ws_partner;
  nn::model_forward<float>(solo, solo_params.data(), own.data(), T, B, ws_solo, nullptr);
  nn::model_forward<float>(partner, params.data(), both.data(), T, B, ws_partner, nullptr);
  ASSERT_EQ(ws_solo.z.size(), ws_partner.z.size());
  for (std::size_t i = 0; i < ws_solo.z.size(); ++i) ASSERT_NEAR(ws_partner.z[i], ws_solo.z[i], 1e-5) << i;
}

Corpus couples() {
  return test::salsa_couples({{"01", "16"}, {"02", "17"}, {"03", "18"}}, 400, 0.34);
}

std::vector<float> normalization_of_run(const fs::path& run, const char* which) {
  return read_json_file(run / "config.json").at("normalization").at(which).get<std::vector<float>>();
}

TEST(PartnerFromSolo, ItReadsItsOwnValuesAsTheSoloRunAndResumesWithoutIt) {
  const Corpus pairs = couples();
  test::TempDir dir;
  TrainConfig solo = test::tiny_config(kSolo);
  solo.coords = Coordinates::RootRelative;
  train(dancers_corpus(pairs), "dancers", solo, dir.path / "solo", false, [](const StepReport&) {});

  TrainConfig partner = test::tiny_partner_config(kSolo, 4);
  partner.init = (dir.path / "solo").string();
  train(pairs, "couples", partner, dir.path / "partner", false, [](const StepReport&) {});
  const std::vector<float> solo_mean = normalization_of_run(dir.path / "solo", "mean");
  const std::vector<float> mean = normalization_of_run(dir.path / "partner", "mean");
  const std::vector<float> spread = normalization_of_run(dir.path / "partner", "std");
  const Normalization rows = partner_frames(pairs, Coordinates::RootRelative, {}, "couples").normalization;
  ASSERT_EQ(mean.size(), 150u);
  for (std::size_t i = 0; i < 75; ++i) EXPECT_EQ(mean[i], solo_mean[i]) << i;
  for (std::size_t i = 75; i < 150; ++i) {  // the leader's values: the partner's training rows
    EXPECT_FLOAT_EQ(mean[i], rows.mean[i]) << i;
    EXPECT_FLOAT_EQ(spread[i], rows.std[i]) << i;
  }
  EXPECT_NE(mean[1], rows.mean[1]);  // the root's height: the solo run's dancers were not only followers

  fs::remove_all(dir.path / "solo");
  partner.steps = 8;
  train(pairs, "couples", partner, dir.path / "partner", true, [](const StepReport&) {});
  EXPECT_EQ(normalization_of_run(dir.path / "partner", "mean"), mean);

  // Fine-tuned again (auto-conditioning, as the shipped duet is): the same values.
  TrainConfig again = test::tiny_partner_config(kSolo, 2);
  again.init = (dir.path / "partner").string();
  again.auto_condition = 2;
  train(pairs, "couples", again, dir.path / "again", false, [](const StepReport&) {});
  EXPECT_EQ(normalization_of_run(dir.path / "again", "mean"), mean);
  EXPECT_EQ(normalization_of_run(dir.path / "again", "std"), spread);
}

TEST(PartnerFromSolo, AnotherModelIsRefused) {
  const Corpus pairs = couples();
  test::TempDir dir;
  TrainConfig solo = test::tiny_config(kSolo);
  solo.coords = Coordinates::RootRelative;
  solo.model.hidden = 16;
  solo.steps = 2;
  train(dancers_corpus(pairs), "dancers", solo, dir.path / "solo", false, [](const StepReport&) {});
  TrainConfig partner = test::tiny_partner_config(kSolo, 2);
  partner.init = (dir.path / "solo").string();
  EXPECT_THROW(train(pairs, "couples", partner, dir.path / "partner", false, [](const StepReport&) {}), ParameterError);
}

}  // namespace
}  // namespace chor::train
