// A score danced back with a vocabulary run (issue 32, chor compose): the
// codes each phrase reads and their joins, scores read from JSON and text,
// the composition phrase after phrase, chor compose as a user runs it, and
// what it refuses.
#include <filesystem>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/atomic_file.hpp"
#include "common/errors.hpp"
#include "generate/compose.hpp"
#include "generate/notation.hpp"
#include "model/model.hpp"
#include "motion/clip_store.hpp"
#include "test_util.hpp"
#include "tiny_run.hpp"
#include "vocabulary_run.hpp"

namespace chor::generate {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

float code_at(const ScoreCodes& codes, long frame) {
  float z = 0;
  codes.code_at(frame, &z);
  return z;
}

// Phrases of 10 frames, one value each: 0, 1, 2, blended over 4 frames centred on each join.
TEST(Compose, EachFrameReadsItsPhrasesCodeBlendedAcrossTheJoins) {
  const ScoreCodes codes{.latent = 1, .phrase_frames = 10, .join_frames = 4, .z = {0, 1, 2}};
  ASSERT_EQ(codes.phrases(), 3u);
  for (long f = -3; f <= 7; ++f) EXPECT_EQ(code_at(codes, f), 0) << f;
  EXPECT_FLOAT_EQ(code_at(codes, 8), 0.125f);
  EXPECT_FLOAT_EQ(code_at(codes, 9), 0.375f);
  EXPECT_FLOAT_EQ(code_at(codes, 10), 0.625f);
  EXPECT_FLOAT_EQ(code_at(codes, 11), 0.875f);
  for (long f = 12; f <= 17; ++f) EXPECT_EQ(code_at(codes, f), 1) << f;
  EXPECT_FLOAT_EQ(code_at(codes, 19), 1.375f);
  for (long f = 22; f <= 40; ++f) EXPECT_EQ(code_at(codes, f), 2) << "the last phrase's to the end, and after: " << f;
  const ScoreCodes switched{.latent = 1, .phrase_frames = 10, .join_frames = 0, .z = {0, 1, 2}};
  EXPECT_EQ(code_at(switched, 9), 0);
  EXPECT_EQ(code_at(switched, 10), 1);
}

TEST(Compose, ScoresAreReadFromTextAndFromTheJsonNotateWrites) {
  const Score text = score_from_text("M12 M03,M03\n M07 ", "hand");
  ASSERT_EQ(text.phrases.size(), 4u);
  EXPECT_EQ(text.phrases[1].symbol, "M03");
  EXPECT_EQ(text.phrases[3].symbol, "M07");
  EXPECT_TRUE(text.phrases[0].z.empty());
  test::expect_input_error([] { score_from_text("  , ", "hand.txt"); }, "hand.txt", "");
  const json j = {{"format", "chor.score"},
                  {"fps", 30},
                  {"phrase_frames", 10},
                  {"phrases", {{{"start", 0}, {"symbol", "M01"}, {"z", {0.5, -1}}}, {{"symbol", "M00"}}}}};
  const Score read = score_from_json(j, "s.json");
  ASSERT_EQ(read.phrases.size(), 2u);
  EXPECT_EQ(read.phrases[0].z, (std::vector<float>{0.5f, -1}));
  EXPECT_TRUE(read.phrases[1].z.empty());
  json bad = j;
  bad["phrases"][1].erase("symbol");
  test::expect_input_error([&] { score_from_json(bad, "s.json"); }, "s.json", "symbol");
  bad = j;
  bad["format"] = "chor.clip";
  test::expect_input_error([&] { score_from_json(bad, "s.json"); }, "s.json", "format");
  test::TempDir tmp;
  write_file_atomic(tmp.path / "s.json", j.dump());
  EXPECT_EQ(read_score((tmp.path / "s.json").string()).phrases[0].symbol, "M01");
  write_file_atomic(tmp.path / "s.txt", "M02 M04\n");
  EXPECT_EQ(read_score((tmp.path / "s.txt").string()).phrases[1].symbol, "M04");
  EXPECT_EQ(read_score("M05").phrases[0].symbol, "M05") << "not a file: the score itself";
  write_file_atomic(tmp.path / "broken.json", "{\"format\": \"chor.score\", ");
  test::expect_input_error([&] { read_score((tmp.path / "broken.json").string()); }, (tmp.path / "broken.json").string(),
                           "");
}

TEST(Compose, EachPhraseDancesFromItsOwnCodeOrItsSymbolsAndUnknownSymbolsAreRefused) {
  const model::Vocabulary v = model::load_vocabulary(test::vocabulary_run());
  ASSERT_GE(v.symbols.size(), 2u);
  const std::string a = v.symbols[0].name, b = v.symbols[1].name;
  Score score = score_from_text(a + " " + b, "score");
  score.phrases[0].z = {1, 2, 3, 4};
  const ScoreCodes codes = score_codes(score, v, {}, "score");
  ASSERT_EQ(codes.z.size(), 8u);
  EXPECT_EQ(std::vector<float>(codes.z.begin(), codes.z.begin() + 4), score.phrases[0].z);
  EXPECT_EQ(std::vector<float>(codes.z.begin() + 4, codes.z.end()), v.symbols[1].centroid);
  EXPECT_EQ(codes.join_frames, 6) << "0.2 s at 30 fps";
  const ScoreCodes centroids = score_codes(score, v, {.from_symbols = true}, "score");
  EXPECT_EQ(std::vector<float>(centroids.z.begin(), centroids.z.begin() + 4), v.symbols[0].centroid);
  const std::string message =
      test::expect_input_error([&] { score_codes(score_from_text(a + " M77", "s.txt"), v, {}, "s.txt"); }, "s.txt",
                               "phrases[1].symbol");
  EXPECT_NE(message.find("M77"), std::string::npos) << message;
  score.phrases[0].z = {1, 2};
  test::expect_input_error([&] { score_codes(score, v, {}, "s.json"); }, "s.json", "phrases[0].z");
  Score other = score_from_text(a, "s");
  other.phrase_frames = 30;
  test::expect_input_error([&] { score_codes(other, v, {}, "s.json"); }, "s.json", "phrase_frames");
  EXPECT_THROW(score_codes(score_from_text(a, "s"), v, {.join_seconds = 0.5}, "s"), ParameterError)
      << "a join longer than a phrase";
}

// The decoder dances the score phrase after phrase: two scores alike in their first phrase dance alike until
// the join before the second begins, and apart after it.
TEST(Compose, ACompositionIsItsScoresPhrasesOneAfterAnother) {
  const model::Model m = model::load_run(test::vocabulary_run());
  const model::Vocabulary v = model::load_vocabulary(test::vocabulary_run());
  const std::string a = v.symbols[0].name, b = v.symbols[1].name;
  const Score ab = score_from_text(a + " " + b + " " + a, "score"), aa = score_from_text(a + " " + a + " " + a, "score");
  const Clip start = composition_start(m, v, ab);
  ASSERT_EQ(start.frames(), 1u);
  EXPECT_EQ(start.positions, std::vector<float>(v.symbols[0].phrase.begin(), v.symbols[0].phrase.begin() + 75));
  Settings settings;
  settings.variations = 2;
  const std::vector<Clip> one = compose(m, score_codes(ab, v, {}, "score"), start, settings, "c");
  const std::vector<Clip> two = compose(m, score_codes(aa, v, {}, "score"), start, settings, "c");
  ASSERT_EQ(one.size(), 2u);
  EXPECT_EQ(one[0].name, "c1");
  EXPECT_EQ(one[0].frames(), 30u);
  EXPECT_TRUE(one[0].skeleton.same_joints(m.skeleton));
  for (float x : one[0].positions) ASSERT_TRUE(std::isfinite(x));
  EXPECT_NE(one[0].positions, one[1].positions) << "variations are sampled apart";
  const std::size_t joined = 10 - 3;  // the first frame whose code is blended toward the second phrase's
  const auto frames = [](const Clip& c, std::size_t from, std::size_t to) {
    return std::vector<float>(c.positions.begin() + static_cast<std::ptrdiff_t>(from * 75),
                              c.positions.begin() + static_cast<std::ptrdiff_t>(to * 75));
  };
  for (std::size_t t = 0; t < joined; ++t) EXPECT_EQ(frames(one[0], t, t + 1), frames(two[0], t, t + 1)) << t;
  EXPECT_NE(frames(one[0], joined, joined + 1), frames(two[0], joined, joined + 1)) << "the blend's first frame";
  EXPECT_EQ(compose(m, score_codes(ab, v, {}, "score"), start, settings, "c")[1].positions, one[1].positions)
      << "one seed, one composition";
}

TEST(Compose, ASoloModelIsRefusedWithTheVerbThatDancesIt) {
  const model::Model solo = model::load_run(fs::path(CHOR_SOURCE_DIR) / "models/cmu-dance");
  const ScoreCodes codes{.latent = 4, .phrase_frames = 10, .join_frames = 0, .z = {0, 0, 0, 0}};
  try {
    compose(solo, codes, slice_frames(test::short_salsa_corpus().clips[0].clip, 0, 1), Settings{}, "c");
    ADD_FAILURE() << "a solo model composed";
  } catch (const ParameterError& e) {
    EXPECT_NE(std::string(e.what()).find("--model"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("chor generate --prime"), std::string::npos) << e.what();
  }
}

TEST(Compose, TheCliDancesANotatedScoreAndAHandWrittenOne) {
  test::TempDir tmp;
  const std::string run = test::vocabulary_run().string();
  const fs::path score = tmp.path / "score.json";
  const auto notated = test::run_chor("notate -q --model " + run + " " + test::salsa("02.bvh") + ":0-120 --fps-in 60 -o " +
                                      score.string());
  ASSERT_EQ(notated.exit_code, 0) << notated.output;
  const auto r = test::run_chor("compose --model " + run + " " + score.string() + " -o " + (tmp.path / "out").string() +
                                " --format bvh,npy,csv --variations 2");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("composed 6 phrases (60 frames, 2.0 s at 30 fps; 6 from their own codes"), std::string::npos)
      << r.output;
  const json manifest = read_json_file(tmp.path / "out" / "compose.json");
  EXPECT_EQ(manifest.at("format"), "chor.composition");
  EXPECT_EQ(manifest.at("score").at("symbols").size(), 6u);
  EXPECT_EQ(manifest.at("variations").size(), 2u);
  for (const char* file : {"composition1.bvh", "composition2.npy", "composition1.csv", "composition1.json"})
    EXPECT_TRUE(fs::exists(tmp.path / "out" / file)) << file;
  EXPECT_EQ(load_clip(tmp.path / "out" / "composition1.json").frames(), 60u);
  const model::Vocabulary v = model::load_vocabulary(run);
  const auto hand = test::run_chor("compose --model " + run + " \"" + v.symbols[1].name + " " + v.symbols[0].name +
                                   "\" --from symbols -o " + (tmp.path / "hand").string());
  ASSERT_EQ(hand.exit_code, 0) << hand.output;
  EXPECT_NE(hand.output.find("0 from their own codes, 2 from their symbols'"), std::string::npos) << hand.output;
  EXPECT_EQ(read_json_file(tmp.path / "hand" / "compose.json").at("start").at("prototype"), v.symbols[1].name);
  const auto unknown = test::run_chor("compose --model " + run + " \"M99\" -o " + (tmp.path / "x").string());
  EXPECT_EQ(unknown.exit_code, 1) << unknown.output;
  EXPECT_NE(unknown.output.find("M99: the vocabulary has no such symbol"), std::string::npos) << unknown.output;
  EXPECT_FALSE(fs::exists(tmp.path / "x"));
  const auto solo = test::run_chor(std::string("compose --model ") + CHOR_SOURCE_DIR + "/models/cmu-dance M00 -o " +
                                   (tmp.path / "y").string());
  EXPECT_EQ(solo.exit_code, 2) << solo.output;
  EXPECT_NE(solo.output.find("chor generate --prime"), std::string::npos) << solo.output;
}

}  // namespace
}  // namespace chor::generate
