// A model that reads a condition beside its own frame (nn::ModelConfig::
// condition) in a run folder: config.json says so only when it has one, and
// the weights go through model.safetensors with layer 0's W_ih as wide as
// the frame read.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/atomic_file.hpp"
#include "common/errors.hpp"
#include "common/safetensors.hpp"
#include "model/run_folder.hpp"
#include "train/run_folder.hpp"
#include "train/train_config.hpp"
#include "test_util.hpp"

namespace chor::train {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

TrainConfig partner_config(int condition) {
  TrainConfig c;
  c.model = {.input = 75, .hidden = 16, .layers = 2, .mixtures = 3, .condition = condition};
  return c;
}

TEST(ConditionRun, ConfigJsonHoldsTheConditionOnlyWhenThereIsOne) {
  EXPECT_FALSE(to_json(partner_config(0)).at("model").contains("condition")) << "plain runs' config.json as before";
  json j = to_json(partner_config(75));
  EXPECT_EQ(j.at("model").at("condition"), 75);
  EXPECT_EQ(train_config_from_json(j, "config.json").model.condition, 75);
  j["model"].erase("condition");  // a run from before the condition
  EXPECT_EQ(train_config_from_json(j, "config.json").model.condition, 0);
  for (const json& bad : {json(1.5), json("75"), json(std::int64_t{1} << 40)}) {
    j["model"]["condition"] = bad;
    try {
      train_config_from_json(j, "config.json");
      ADD_FAILURE() << bad << " was read";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("condition"), std::string::npos) << e.what();
    }
  }
  j["model"]["condition"] = -1;  // an integer, but no width
  EXPECT_THROW(train_config_from_json(j, "config.json").validate(), ParameterError);
}

TEST(ConditionRun, ARunFolderRoundTripsTheWiderInputWeights) {
  const test::TempDir tmp;
  const fs::path run = tmp.path / "run";
  fs::create_directories(run);
  const TrainConfig config = partner_config(75);
  const json run_config{{"format", "chor.run"}, {"version", 1}, {"train", to_json(config)}};
  write_file_atomic(run / "config.json", run_config.dump());
  const nn::ModelLayout layout = nn::make_layout(config.model);
  std::vector<float> params;
  nn::init_parameters(layout, 9, params);
  save_best(run, layout, params, 7, 1.0);

  const fs::path file = run / "checkpoints" / "best" / "model.safetensors";
  const SafeTensorsFile f = load_safetensors(file);
  ASSERT_NE(f.find("rnn.layers.0.weight_ih"), nullptr);
  EXPECT_EQ(f.find("rnn.layers.0.weight_ih")->shape, (std::vector<std::size_t>{64, 150}));
  EXPECT_EQ(f.find("rnn.layers.1.weight_ih")->shape, (std::vector<std::size_t>{64, 16}));
  EXPECT_EQ(f.find("head.lin.weight")->shape, (std::vector<std::size_t>{3 * (1 + 1 + 75), 16}))
      << "the head predicts the own 75 values";

  const model::LoadedModel loaded = model::load_model(run, "best");
  EXPECT_EQ(loaded.layout.config.condition, 75);
  EXPECT_EQ(loaded.step, 7);
  EXPECT_TRUE(loaded.params == params);
  // A plain model of the same run cannot take these weights.
  EXPECT_THROW(model::params_from_file(nn::make_layout(partner_config(0).model), f, file.string()), InputError);
}

}  // namespace
}  // namespace chor::train
