// Dropout between the LSTM layers in training (TrainConfig::dropout,
// train/dropout.hpp): the masks' statistics and what they are a function of,
// config.json, the refused probabilities, exact resume, and the CLI.
#include <cmath>
#include <filesystem>
#include <limits>

#include <gtest/gtest.h>

#include "common/errors.hpp"
#include "motion/clip_store.hpp"
#include "train/dropout.hpp"
#include "model/run_folder.hpp"
#include "train/run_folder.hpp"
#include "train/trainer.hpp"
#include "tiny_run.hpp"

namespace chor::train {
namespace {

namespace fs = std::filesystem;

TrainConfig dropout_config(double p) {
  TrainConfig c;
  c.model = {.input = 75, .hidden = 64, .layers = 3, .mixtures = 3};
  c.seq = 32;
  c.batch = 8;
  c.dropout = p;
  return c;
}

// Lane b of a [T, B, H] mask, [T, H].
std::vector<float> lane_of(const std::vector<float>& mask, int T, int B, int H, int b) {
  std::vector<float> lane;
  for (int t = 0; t < T; ++t) {
    const auto from = mask.begin() + (static_cast<std::ptrdiff_t>(t) * B + b) * H;
    lane.insert(lane.end(), from, from + H);
  }
  return lane;
}

TEST(DropoutTraining, MasksKeepOneMinusPOfTheValuesScaledByItsInverse) {
  for (double p : {0.2, 0.5}) {
    const TrainConfig c = dropout_config(p);
    nn::LayerDropout<float> d;
    draw_dropout_masks(c, 7, {0, c.batch}, d);
    ASSERT_EQ(d.masks.size(), 2u) << "one mask for each layer below the top";
    const float kept = static_cast<float>(1 / (1 - p));
    for (const std::vector<float>& mask : d.masks) {
      ASSERT_EQ(mask.size(), static_cast<std::size_t>(c.seq) * c.batch * c.model.hidden);
      std::size_t n = 0;
      for (float m : mask) {
        ASSERT_TRUE(m == 0.f || m == kept) << m;
        n += m != 0.f;
      }
      // 16384 values: the kept fraction's standard deviation is under 0.004.
      EXPECT_NEAR(static_cast<double>(n) / static_cast<double>(mask.size()), 1 - p, 0.02) << "p " << p;
    }
    EXPECT_NE(d.masks[0], d.masks[1]) << "each layer draws its own";
  }
}

TEST(DropoutTraining, MasksAreAFunctionOfSeedStepAndLaneAlone) {
  const TrainConfig c = dropout_config(0.3);
  const int T = c.seq, B = c.batch, H = c.model.hidden;
  nn::LayerDropout<float> a, b;
  draw_dropout_masks(c, 5, {0, B}, a);
  draw_dropout_masks(c, 5, {0, B}, b);
  EXPECT_EQ(a.masks, b.masks) << "the same (seed, step) drew other masks";
  draw_dropout_masks(c, 6, {0, B}, b);
  EXPECT_NE(a.masks[0], b.masks[0]) << "another step drew the same mask";
  TrainConfig other = c;
  other.seed = 2;
  draw_dropout_masks(other, 5, {0, B}, b);
  EXPECT_NE(a.masks[0], b.masks[0]) << "another seed drew the same mask";
  // A rank's shard draws exactly its lanes of the whole batch's masks.
  nn::LayerDropout<float> shard;
  draw_dropout_masks(c, 5, {3, 2}, shard);
  ASSERT_EQ(shard.masks.size(), 2u);
  for (std::size_t l = 0; l < 2; ++l)
    for (int k = 0; k < 2; ++k)
      EXPECT_EQ(lane_of(shard.masks[l], T, 2, H, k), lane_of(a.masks[l], T, B, H, 3 + k))
          << "layer " << l << " lane " << k;
  EXPECT_NE(lane_of(a.masks[0], T, B, H, 0), lane_of(a.masks[0], T, B, H, 1)) << "lanes draw their own";
  // p = 0 draws nothing: model_loss then takes the plain path, bit for bit.
  draw_dropout_masks(dropout_config(0), 5, {0, B}, a);
  EXPECT_TRUE(a.masks.empty());
}

TEST(DropoutTraining, ConfigJsonRecordsItAndRunsWithoutItReadZero) {
  TrainConfig c = test::tiny_config();
  c.dropout = 0.25;
  nlohmann::json j = to_json(c);
  EXPECT_EQ(j.at("dropout"), 0.25);
  EXPECT_EQ(train_config_from_json(j, "config.json").dropout, 0.25);
  j.erase("dropout");  // a run from before dropout
  EXPECT_EQ(train_config_from_json(j, "config.json").dropout, 0.0);
}

TEST(DropoutTraining, ProbabilitiesOutsideZeroToOneAndASingleLayerAreRefused) {
  for (double p : {1.5, 1.0, -0.1, std::numeric_limits<double>::quiet_NaN()}) {
    TrainConfig c = test::tiny_config();
    c.dropout = p;
    try {
      c.validate();
      FAIL() << "accepted --dropout " << p;
    } catch (const ParameterError& e) {
      EXPECT_NE(std::string(e.what()).find("--dropout"), std::string::npos) << e.what();
    }
  }
  TrainConfig one = test::tiny_config();
  one.model.layers = 1;
  one.dropout = 0.2;
  EXPECT_THROW(one.validate(), ParameterError) << "one layer has no layer above it to drop into";
  one.dropout = 0;
  EXPECT_NO_THROW(one.validate());
}

void quietly_train(const TrainConfig& c, const fs::path& run, bool resume) {
  train(test::short_salsa_corpus(), "corpus", c, run, resume, [](const StepReport&) {});
}

TEST(DropoutTraining, ResumingGivesTheSameWeightsAsOneRun) {
  struct Case {
    const char* name;
    bool tbptt;
    int auto_condition;
  };
  for (const Case& k : {Case{"plain", false, 0}, Case{"truncated BPTT", true, 0}, Case{"auto-conditioned", false, 4}}) {
    test::TempDir tmp;
    TrainConfig c = test::tiny_config();
    c.checkpoint_every = 10;
    c.tbptt = k.tbptt;
    c.auto_condition = k.auto_condition;
    c.dropout = 0.2;
    quietly_train(c, tmp.path / "once", false);
    c.steps = 10;
    quietly_train(c, tmp.path / "twice", false);
    const nlohmann::json written = read_json_file(tmp.path / "twice" / "config.json");
    TrainConfig again = train_config_from_json(written.at("train"), "config.json");
    EXPECT_EQ(again.dropout, 0.2);
    again.steps = 20;
    quietly_train(again, tmp.path / "twice", true);
    const std::vector<float> once = model::load_model(tmp.path / "once", "latest").params;
    EXPECT_TRUE(once == model::load_model(tmp.path / "twice", "latest").params) << k.name << ": 10 + resume + 10 steps differ";
    // The masks acted: without them the same 20 steps end elsewhere.
    c.steps = 20;
    c.dropout = 0;
    quietly_train(c, tmp.path / "plain", false);
    EXPECT_FALSE(once == model::load_model(tmp.path / "plain", "latest").params) << k.name;
  }
}

TEST(DropoutTraining, CliTrainsWithItAndRefusesOneAndAHalf) {
  test::TempDir tmp;
  save_corpus(test::short_salsa_corpus(), tmp.path / "corpus", false);
  const std::string common = fmt::format("train {} --layers 2 --hidden 16 --mixtures 2 --seq 8 --batch 2 --steps 3 "
                                         "--val-windows 2 -q",
                                         (tmp.path / "corpus").string());
  const test::CliResult ok = test::run_chor(common + " --dropout 0.25 -o " + (tmp.path / "run").string());
  ASSERT_EQ(ok.exit_code, 0) << ok.output;
  EXPECT_EQ(read_json_file(tmp.path / "run" / "config.json").at("train").at("dropout"), 0.25);
  const test::CliResult bad = test::run_chor(common + " --dropout 1.5 -o " + (tmp.path / "bad").string());
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
  EXPECT_NE(bad.output.find("--dropout: must be a probability"), std::string::npos) << bad.output;
}

}  // namespace
}  // namespace chor::train
