// The studio with a movement vocabulary (issue 32): the palette's symbols and
// their poses, a recording's score for the strip under its timeline, a score
// danced back as a job (from a symbol's prototype, or continuing a recording
// in a symbol's style), and the refusals, each a 400 or 409 naming the field.
#include <filesystem>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "generate/compose.hpp"
#include "model/model.hpp"
#include "studio_fixture.hpp"
#include "vocabulary_run.hpp"

namespace chor::test {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct StudioVocabulary : StudioFixture {
  std::unique_ptr<serve::Studio> with_vocabulary;

  // No solo run is trained: the fixture's studio has no model (and no vocabulary), this one a vocabulary.
  static void SetUpTestSuite() {}

  void SetUp() override {
    StudioFixture::SetUp();
    serve::StudioConfig c = config();
    c.vocabulary = vocabulary_run();
    with_vocabulary = std::make_unique<serve::Studio>(c);
  }
  serve::Response handle(const serve::Request& r) { return with_vocabulary->handle(r); }
};

TEST_F(StudioVocabulary, ThePaletteHoldsEverySymbolWithPosesOfItsPrototype) {
  const model::Vocabulary v = model::load_vocabulary(vocabulary_run());
  const serve::Response r = handle(get("/api/vocabulary"));
  ASSERT_EQ(r.status, 200) << r.body;
  const json j = r.json();
  EXPECT_EQ(j["phrase_frames"], 10);
  EXPECT_EQ(j["parents"].size(), 25u);
  ASSERT_EQ(j["symbols"].size(), v.symbols.size());
  for (std::size_t k = 0; k < v.symbols.size(); ++k) {
    const json& s = j["symbols"][k];
    EXPECT_EQ(s["name"], v.symbols[k].name);
    EXPECT_EQ(s["count"], v.symbols[k].count);
    ASSERT_EQ(s["poses"].size(), static_cast<std::size_t>(serve::kPalettePoses));
    ASSERT_EQ(s["poses"][0].size(), 75u);
    // The first pose is the prototype's first frame, the last its last.
    EXPECT_NEAR(s["poses"][0][1].get<double>(), v.symbols[k].phrase[1], 1e-4);
    EXPECT_NEAR(s["poses"][4][1].get<double>(), v.symbols[k].phrase[9 * 75 + 1], 1e-4);
  }
  expect_error(studio->handle(get("/api/vocabulary")), 409, "--vocabulary");
}

TEST_F(StudioVocabulary, ARecordingsScoreIsItsWholePhrasesSymbols) {
  const serve::Response r = handle(post("/api/notate", json{{"recording", salsa_phrase("02.bvh", 0, 240)}}));
  ASSERT_EQ(r.status, 200) << r.body;
  const json score = r.json();
  EXPECT_EQ(score["format"], "chor.score");
  ASSERT_EQ(score["phrases"].size(), 12u) << "240 frames at 60 fps: 120 at 30, 12 phrases of 10";
  EXPECT_EQ(score["phrases"][3]["start"], 30);
  expect_error(handle(post("/api/notate", json{{"recording", salsa_phrase("02.bvh", 0, 12)}})), 400,
               "shorter than one phrase");
  expect_error(handle(post("/api/notate", json::object())), 400, "recording");
}

TEST_F(StudioVocabulary, AComposedScoreIsAJobOfVariationsPhraseAfterPhrase) {
  const model::Vocabulary v = model::load_vocabulary(vocabulary_run());
  const json body = {{"score", json::array({v.symbols[0].name, v.symbols[1].name, v.symbols[0].name})},
                     {"variations", 2},
                     {"seed", 4}};
  const serve::Response r = handle(post("/api/compose", body));
  ASSERT_EQ(r.status, 202) << r.body;
  const json done = wait_job(*with_vocabulary, r.json()["job"].get<long>());
  ASSERT_EQ(done["state"], "done") << done.dump().substr(0, 300);
  const json& result = done["result"];
  EXPECT_EQ(result["kind"], "composition");
  EXPECT_EQ(result["symbols"].size(), 3u);
  ASSERT_EQ(result["variations"].size(), 2u);
  EXPECT_EQ(result["variations"][0]["frames"], 30);
  // The library's composition of the same score and seed, frame for frame (to the view's 0.1 mm).
  const model::Model m = model::load_run(vocabulary_run());
  const generate::Score score = generate::score_from_text(v.symbols[0].name + " " + v.symbols[1].name + " " +
                                                              v.symbols[0].name, "score");
  generate::Settings s = serve::read_settings(body, serve::Limits{});
  const std::vector<Clip> clips = generate::compose(m, generate::score_codes(score, v, {}, "score"),
                                                    generate::composition_start(m, v, score), s, "c");
  const json& positions = result["variations"][1]["positions"];
  ASSERT_EQ(positions.size(), clips[1].positions.size());
  for (std::size_t i = 0; i < positions.size(); ++i) ASSERT_NEAR(positions[i].get<double>(), clips[1].positions[i], 1e-4);
}

TEST_F(StudioVocabulary, ContinuingARecordingInASymbolsStyleStartsFromItsLastFrame) {
  const model::Vocabulary v = model::load_vocabulary(vocabulary_run());
  const json body = {{"score", v.symbols[2].name + " " + v.symbols[2].name},
                     {"from", "symbols"},
                     {"prime", salsa_phrase("02.bvh", 0, 240)}};
  const serve::Response r = handle(post("/api/compose", body));
  ASSERT_EQ(r.status, 202) << r.body;
  const json done = wait_job(*with_vocabulary, r.json()["job"].get<long>());
  ASSERT_EQ(done["state"], "done") << done.dump().substr(0, 300);
  const json& first = done["result"]["variations"][0];
  EXPECT_EQ(first["frames"], 20);
  // It starts where the recording ended: it is the library's composition from the prime's last frame.
  const model::Model m = model::load_run(vocabulary_run());
  const Clip prime = generate::read_prime(m, salsa("02.bvh"), {0, 240}, salsa_options());
  const generate::Score score = generate::score_from_text(v.symbols[2].name + " " + v.symbols[2].name, "score");
  const std::vector<Clip> clips = generate::compose(m, generate::score_codes(score, v, {.from_symbols = true}, "score"),
                                                    prime, serve::read_settings(body, serve::Limits{}), "c");
  ASSERT_EQ(first["positions"].size(), clips[0].positions.size());
  for (std::size_t i = 0; i < clips[0].positions.size(); ++i)
    ASSERT_NEAR(first["positions"][i].get<double>(), clips[0].positions[i], 1e-4) << i;
}

TEST_F(StudioVocabulary, BadScoresAreRefusedNamingTheSymbolOrField) {
  expect_error(handle(post("/api/compose", json{{"score", "M00 M77"}})), 400, "M77");
  expect_error(handle(post("/api/compose", json::object())), 400, "score");
  expect_error(handle(post("/api/compose", json{{"score", json::array({1, 2})}})), 400, "score");
  expect_error(handle(post("/api/compose", json{{"score", "M00"}, {"from", "centroids"}})), 400, "from");
  expect_error(handle(post("/api/compose", json{{"score", "M00"}, {"join_seconds", 50}})), 400, "join_seconds");
  std::string long_score;
  for (int i = 0; i < 601; ++i) long_score += "M00 ";
  expect_error(handle(post("/api/compose", json{{"score", long_score}})), 400, "at most 600");
  expect_error(studio->handle(post("/api/compose", json{{"score", "M00"}})), 409, "--vocabulary");
  EXPECT_TRUE(with_vocabulary->jobs().list().empty());
}

TEST_F(StudioVocabulary, AStudioGivenARunOfAnotherKindAsItsVocabularyWillNotStart) {
  serve::StudioConfig c = config();
  c.vocabulary = fs::path(CHOR_SOURCE_DIR) / "models/cmu-dance";  // a solo model
  EXPECT_THROW(serve::Studio{c}, ParameterError);
}

}  // namespace
}  // namespace chor::test
