// Training on an augmented corpus (TrainConfig::augment): config.json records
// it, a resumed run rebuilds the same copies, and the CLI refuses bad words.
#include <filesystem>

#include <gtest/gtest.h>

#include "common/errors.hpp"
#include "motion/augment.hpp"
#include "motion/clip_store.hpp"
#include "motion/couple_import.hpp"
#include "model/run_folder.hpp"
#include "train/run_folder.hpp"
#include "train/trainer.hpp"
#include "train/windows.hpp"
#include "tiny_run.hpp"

namespace chor::train {
namespace {

namespace fs = std::filesystem;

const Corpus& salsa_corpus() { return test::short_salsa_corpus(); }

// The tiny model, root-relative, on every augmentation, checkpointed every 10 steps.
TrainConfig tiny_config(long steps) {
  TrainConfig c = test::tiny_config();
  c.steps = steps;
  c.checkpoint_every = 10;
  c.coords = Coordinates::RootRelative;
  c.augment = parse_augment("mirror,yaw,tempo");
  return c;
}

void quietly_train(const TrainConfig& c, const fs::path& run, bool resume) {
  train(salsa_corpus(), "corpus", c, run, resume, [](const StepReport&) {});
}

TEST(AugmentTraining, ConfigRecordsItAndAResumedRunRebuildsTheSameCopies) {
  test::TempDir tmp;
  quietly_train(tiny_config(20), tmp.path / "once", false);
  quietly_train(tiny_config(10), tmp.path / "twice", false);
  // Resumed as chor train --resume does: the configuration from config.json.
  const nlohmann::json config = read_json_file(tmp.path / "twice" / "config.json");
  TrainConfig again = train_config_from_json(config.at("train"), "config.json");
  EXPECT_EQ(config.at("train").at("augment").at("transforms"), nlohmann::json({"mirror", "yaw", "tempo"}));
  EXPECT_EQ(augment_to_json(again.augment), augment_to_json(tiny_config(10).augment));
  again.steps = 20;
  quietly_train(again, tmp.path / "twice", true);
  const std::vector<float> once = model::load_model(tmp.path / "once", "latest").params;
  EXPECT_TRUE(once == model::load_model(tmp.path / "twice", "latest").params) << "10 + resume + 10 steps differ from 20";

  // The normalization recorded is that of the augmented training frames, in the run's coordinates.
  const Corpus expected = in_coordinates(augment_corpus(salsa_corpus(), again.augment, again.seed), again.coords);
  EXPECT_EQ(config.at("normalization").at("mean").get<std::vector<float>>(), expected.normalization.mean);
  const Corpus plain = in_coordinates(salsa_corpus(), again.coords);
  EXPECT_NE(config.at("normalization").at("mean").get<std::vector<float>>(), plain.normalization.mean);

  // An unknown transform in config.json is refused, naming the field.
  nlohmann::json bad = config.at("train");
  bad["augment"]["transforms"] = {"mirror", "flip"};
  try {
    train_config_from_json(bad, "config.json");
    FAIL() << "accepted transform 'flip'";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "train.augment.transforms");
    EXPECT_NE(std::string(e.what()).find("'flip'"), std::string::npos) << e.what();
  }
}

TEST(AugmentTraining, RunsWithoutAugmentationWriteNoAugmentField) {
  test::TempDir tmp;
  TrainConfig c = tiny_config(2);
  c.augment = {};
  quietly_train(c, tmp.path / "run", false);
  EXPECT_FALSE(read_json_file(tmp.path / "run" / "config.json").at("train").contains("augment"));
}

TEST(AugmentTraining, CliTrainsWithMirrorAndRefusesUnknownWords) {
  test::TempDir tmp;
  save_corpus(salsa_corpus(), tmp.path / "corpus", false);
  const std::string common = fmt::format("train {} --layers 1 --hidden 16 --mixtures 2 --seq 8 --batch 2 --steps 3 "
                                         "--val-windows 2 -q",
                                         (tmp.path / "corpus").string());
  const test::CliResult ok = test::run_chor(common + " --augment mirror -o " + (tmp.path / "run").string());
  ASSERT_EQ(ok.exit_code, 0) << ok.output;
  const nlohmann::json config = read_json_file(tmp.path / "run" / "config.json");
  EXPECT_EQ(config.at("train").at("augment").at("transforms"), nlohmann::json({"mirror"}));

  const test::CliResult bad = test::run_chor(common + " --augment mirror,flip -o " + (tmp.path / "bad").string());
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
  EXPECT_NE(bad.output.find("--augment: 'flip'"), std::string::npos) << bad.output;

  const test::CliResult no_map = test::run_chor(common + " --augment mirror --mirror-map " +
                                                (tmp.path / "absent.json").string() + " -o " +
                                                (tmp.path / "nomap").string());
  EXPECT_EQ(no_map.exit_code, 1) << no_map.output;
  EXPECT_NE(no_map.output.find("absent.json"), std::string::npos) << no_map.output;

  const test::CliResult one_body = test::run_chor(common + " --augment swap -o " + (tmp.path / "swap").string());
  EXPECT_EQ(one_body.exit_code, 2) << one_body.output;
  EXPECT_NE(one_body.output.find("needs a couple corpus"), std::string::npos) << one_body.output;
}

// Two real takes, 10 s of each, as couples; one held out.
const Corpus& couple_corpus() {
  static const Corpus corpus = [] {
    std::vector<Clip> clips;
    for (const auto& [a, b] : {std::pair{"01.bvh", "16.bvh"}, std::pair{"02.bvh", "17.bvh"}})
      clips.push_back(slice_frames(import_couple({test::salsa(a), test::salsa(b)}, test::salsa_options(), a), 0, 300));
    return build_corpus(std::move(clips), {.val_fraction = 0.5, .mode = "clips", .seed = 1}, "kinect25-couple");
  }();
  return corpus;
}

TEST(AugmentTraining, ACoupleCorpusTrainsWithEitherPartnerLeading) {
  test::TempDir tmp;
  TrainConfig c = tiny_config(4);
  c.model.input = 150;  // two bodies of 25 joints
  c.val_every = 2;
  c.augment = parse_augment("mirror,swap");
  train(couple_corpus(), "corpus", c, tmp.path / "run", false, [](const StepReport&) {});
  const nlohmann::json config = read_json_file(tmp.path / "run" / "config.json");
  EXPECT_EQ(config.at("train").at("augment").at("transforms"), nlohmann::json({"mirror", "swap"}));
  EXPECT_EQ(config.at("skeleton").at("name"), "kinect25-couple");
  EXPECT_EQ(config.at("normalization").at("mean").size(), 150u);
  // The normalization is that of the originals and their copies: swapping moves A's statistics to B's slots.
  const Corpus expected = in_coordinates(augment_corpus(couple_corpus(), c.augment, c.seed), c.coords);
  EXPECT_EQ(config.at("normalization").at("mean").get<std::vector<float>>(), expected.normalization.mean);
  // Swapping the dancers of a corpus of one dancer is refused before a step.
  TrainConfig single = tiny_config(2);
  single.augment = parse_augment("swap");
  EXPECT_THROW(quietly_train(single, tmp.path / "single", false), ParameterError);
}

}  // namespace
}  // namespace chor::train
