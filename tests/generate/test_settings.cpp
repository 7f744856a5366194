// generate::Settings' one JSON form (settings.hpp): what generate.json,
// session.json and chor eval's reports hold reads back as it was written;
// files written before a field read as they sampled then; errors name the
// field by its path.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/errors.hpp"
#include "generate/settings.hpp"
#include "test_util.hpp"

namespace chor::generate {
namespace {

using nlohmann::json;

Settings asked() {
  Settings s;
  s.frames = 120;
  s.variations = 4;
  s.seed = 7;
  s.sampling = verb_sampling();
  s.sampling.temperature = 0.8;
  s.sampling.component_temperature = 0.6;
  s.include_prime = true;
  s.bf16 = true;
  s.hold_bones = true;
  s.rigid = true;
  s.plant_feet = true;
  s.reach = 1.5;
  s.hold_hands = true;
  return s;
}

void expect_same(const Settings& a, const Settings& b) {
  EXPECT_EQ(a.frames, b.frames);
  EXPECT_EQ(a.variations, b.variations);
  EXPECT_EQ(a.seed, b.seed);
  EXPECT_EQ(a.sampling.temperature, b.sampling.temperature);
  EXPECT_EQ(a.sampling.sigma_scale, b.sampling.sigma_scale);
  EXPECT_EQ(a.sampling.most_likely, b.sampling.most_likely);
  EXPECT_EQ(a.sampling.noise_frames, b.sampling.noise_frames);
  EXPECT_EQ(a.sampling.component_temperature, b.sampling.component_temperature);
  EXPECT_EQ(a.sampling.sigma_schedule, b.sampling.sigma_schedule);
  EXPECT_EQ(a.sampling.sigma_repeat, b.sampling.sigma_repeat);
  EXPECT_EQ(a.include_prime, b.include_prime);
  EXPECT_EQ(a.bf16, b.bf16);
  EXPECT_EQ(a.hold_bones, b.hold_bones);
  EXPECT_EQ(a.rigid, b.rigid);
  EXPECT_EQ(a.plant_feet, b.plant_feet);
  EXPECT_EQ(a.reach, b.reach);
  EXPECT_EQ(a.hold_hands, b.hold_hands);
}

TEST(SettingsJson, ReadsBackWhatItWrote) {
  const Settings s = asked();
  expect_same(settings_from_json(to_json(s), "generate.json", ""), s);
  Settings model_reach = s;
  model_reach.reach.reset();
  const json j = to_json(model_reach);
  EXPECT_TRUE(j.at("reach_m").is_null());
  expect_same(settings_from_json(j, "generate.json", ""), model_reach);
}

// A session.json generation from before correlated noise, breathing widths and the settle steps.
TEST(SettingsJson, AnOlderFileReadsAsItSampled) {
  const json old = json::parse(R"({"frames": 30, "variations": 2, "seed": 3, "bf16": false,
      "sampling": {"temperature": 1, "sigma_scale": 1, "most_likely": false}})");
  const Settings s = settings_from_json(old, "session.json", "parts[1].provenance");
  EXPECT_EQ(s.frames, 30);
  EXPECT_EQ(s.sampling.noise_frames, 0);
  EXPECT_TRUE(s.sampling.sigma_schedule.empty());
  EXPECT_FALSE(s.rigid || s.hold_bones || s.plant_feet || s.include_prime || s.hold_hands);
  EXPECT_FALSE(s.reach);
}

TEST(SettingsJson, ErrorsNameTheFieldByItsPath) {
  const json good = to_json(asked());
  const std::string at = "parts[1].provenance";
  json missing = good;
  missing["sampling"].erase("temperature");
  test::expect_input_error([&] { settings_from_json(missing, "session.json", at); }, "session.json",
                           at + ".sampling.temperature");
  json wrong = good;
  wrong["hold_bones"] = "yes";
  test::expect_input_error([&] { settings_from_json(wrong, "session.json", at); }, "session.json", at + ".hold_bones");
  json count = good;
  count["variations"] = 0;
  test::expect_input_error([&] { settings_from_json(count, "session.json", at); }, "session.json", at + ".variations");
  json far = good;
  far["reach_m"] = 500;
  const std::string what = test::expect_input_error([&] { settings_from_json(far, "session.json", at); },
                                                    "session.json", at);
  EXPECT_NE(what.find("--reach"), std::string::npos) << what;
}

}  // namespace
}  // namespace chor::generate
