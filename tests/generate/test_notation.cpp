// A recording notated with a vocabulary run (issue 32): one entry a whole
// phrase, each its code and nearest symbol; chor vocab and chor notate as a
// user runs them, and what they refuse.
#include <filesystem>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/errors.hpp"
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

TEST(Notation, EachWholePhraseGetsItsCodeAndNearestSymbol) {
  const model::Model m = model::load_run(test::vocabulary_run());
  const model::Vocabulary v = model::load_vocabulary(test::vocabulary_run());
  ASSERT_GE(v.symbols.size(), 2u);
  EXPECT_LE(v.symbols.size(), 6u);
  const Clip recording = slice_frames(test::short_salsa_corpus().clips[0].clip, 0, 95);
  const Score score = notate(m, v, recording);
  ASSERT_EQ(score.phrases.size(), 9u) << "95 frames hold 9 whole phrases of 10";
  EXPECT_EQ(score.fps, 30);
  EXPECT_EQ(score.phrase_frames, 10);
  for (std::size_t i = 0; i < score.phrases.size(); ++i) {
    const ScorePhrase& p = score.phrases[i];
    EXPECT_EQ(p.start, static_cast<long>(10 * i));
    ASSERT_EQ(p.z.size(), 4u);
    double d = 0, second = 0;
    EXPECT_EQ(p.symbol, v.symbols[v.nearest(p.z.data(), d, second)].name);
    EXPECT_DOUBLE_EQ(p.distance, d);
    EXPECT_GE(p.confidence, 0.0);
    EXPECT_LE(p.confidence, 1.0);
  }
  // A phrase's code is its own frames': notating from frame 10 gives the second phrase's code first
  // (to within the millimetres the recording's own floor moves by).
  const Score later = notate(m, v, slice_frames(recording, 10, 95));
  for (std::size_t j = 0; j < 4; ++j) EXPECT_NEAR(later.phrases[0].z[j], score.phrases[1].z[j], 0.01) << j;
  const json j = to_json(score);
  EXPECT_EQ(j.at("format"), "chor.score");
  EXPECT_EQ(j.at("phrases").at(3).at("start"), 30);
  EXPECT_EQ(j.at("phrases").at(3).at("z").size(), 4u);
}

// The symbols were learned with the weights notate reads (the best): each symbol's prototype,
// a training phrase, notated, is that symbol.
TEST(Notation, EachPrototypeIsNotatedAsItsOwnSymbol) {
  const model::Model m = model::load_run(test::vocabulary_run());
  const model::Vocabulary v = model::load_vocabulary(test::vocabulary_run());
  const CorpusClip& training = test::short_salsa_corpus().clips[0];
  ASSERT_EQ(training.split, Split::Train);
  const Score score = notate(m, v, training.clip);
  int checked = 0;
  for (const model::Symbol& s : v.symbols) {
    ASSERT_EQ(s.prototype.clip, training.clip.name);
    ASSERT_EQ(s.prototype.start % 10, 0);
    EXPECT_EQ(score.phrases.at(static_cast<std::size_t>(s.prototype.start / 10)).symbol, s.name) << s.prototype.start;
    // vocabulary.npy holds the prototype phrase's own positions.
    const Clip phrase = slice_frames(training.clip, static_cast<std::size_t>(s.prototype.start),
                                     static_cast<std::size_t>(s.prototype.start) + 10);
    EXPECT_EQ(s.phrase, phrase.positions) << s.name;
    ++checked;
  }
  EXPECT_GE(checked, 2);
}

TEST(Notation, ARecordingShorterThanAPhraseAndAModelOfAnotherKindAreRefused) {
  const model::Model m = model::load_run(test::vocabulary_run());
  const model::Vocabulary v = model::load_vocabulary(test::vocabulary_run());
  Clip short_one = slice_frames(test::short_salsa_corpus().clips[0].clip, 0, 9);
  short_one.source.path = "short.bvh";
  const std::string message = test::expect_input_error([&] { notate(m, v, short_one); }, "short.bvh", "frames");
  EXPECT_NE(message.find("shorter than one phrase"), std::string::npos) << message;
  const model::Model solo = model::load_run(fs::path(CHOR_SOURCE_DIR) / "models/cmu-dance");
  try {
    notate(solo, v, short_one);
    ADD_FAILURE() << "a solo model notated";
  } catch (const ParameterError& e) {
    EXPECT_NE(std::string(e.what()).find("--model"), std::string::npos) << e.what();
  }
}

TEST(Notation, TheCliPrintsTheVocabularyAndWritesAScore) {
  test::TempDir tmp;
  const auto vocab = test::run_chor("vocab " + test::vocabulary_run().string());
  ASSERT_EQ(vocab.exit_code, 0) << vocab.output;
  EXPECT_NE(vocab.output.find("M00"), std::string::npos) << vocab.output;
  EXPECT_NE(vocab.output.find("prototype"), std::string::npos) << vocab.output;
  const fs::path score = tmp.path / "score.json";
  const auto r = test::run_chor("notate --model " + test::vocabulary_run().string() + " " + test::salsa("02.bvh") +
                                ":0-600 --fps-in 60 -o " + score.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("30 phrases of 10 frames at 30 fps"), std::string::npos) << r.output;
  const json j = read_json_file(score);
  EXPECT_EQ(j.at("format"), "chor.score");
  EXPECT_EQ(j.at("phrases").size(), 30u);
  for (const char* key : {"start", "symbol", "z", "distance"}) EXPECT_TRUE(j.at("phrases").at(0).contains(key)) << key;
  const auto solo = test::run_chor(std::string("vocab ") + CHOR_SOURCE_DIR + "/models/cmu-dance");
  EXPECT_EQ(solo.exit_code, 2) << solo.output;
  const auto shorter = test::run_chor("notate --model " + test::vocabulary_run().string() + " " + test::salsa("02.bvh") +
                                      ":0-10 --fps-in 60");
  EXPECT_EQ(shorter.exit_code, 1) << shorter.output;
  EXPECT_NE(shorter.output.find("shorter than one phrase"), std::string::npos) << shorter.output;
}

}  // namespace
}  // namespace chor::generate
