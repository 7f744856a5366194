// A vocabulary's symbols (issue 32) from codes worked out by hand: k-means finds
// well separated clusters, names them by size, keeps each one's nearest phrase,
// and vocabulary.json reads back as it was written.
#include <cmath>
#include <filesystem>
#include <fstream>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "common/errors.hpp"
#include "model/vocabulary_file.hpp"
#include "test_util.hpp"
#include "train/symbols.hpp"

namespace chor::train {
namespace {

// Three clusters in 2-D: 5 phrases about (0, 0), 3 about (10, 0), 2 about (0, 10), each 0.1 off its centre.
PhraseCodes three_clusters() {
  PhraseCodes c;
  c.latent = 2;
  auto add = [&](float x, float y, const char* clip, long start) {
    c.z.insert(c.z.end(), {x, y});
    c.phrases.push_back({clip, start});
  };
  for (int i = 0; i < 5; ++i) add(i == 2 ? 0.f : 0.1f * (i % 2 ? 1 : -1), 0.f, "a", i * 30);
  for (int i = 0; i < 3; ++i) add(10.f + (i == 1 ? 0.f : 0.1f * (i ? 1 : -1)), 0.f, "b", i * 30);
  for (int i = 0; i < 2; ++i) add(0.f, 10.f + (i ? 0.1f : -0.1f), "c", i * 30);
  return c;
}

TEST(Symbols, KMeansFindsSeparatedClustersAndNamesThemBySize) {
  const model::Vocabulary v = learn_symbols(three_clusters(), 3, 7, 30, 30);
  ASSERT_EQ(v.symbols.size(), 3u);
  EXPECT_EQ(v.phrases, 10);
  const long counts[] = {5, 3, 2};
  const float centres[][2] = {{0, 0}, {10, 0}, {0, 10}};
  for (int k = 0; k < 3; ++k) {
    const model::Symbol& s = v.symbols[k];
    EXPECT_EQ(s.name, fmt::format("M{:02d}", k));
    EXPECT_EQ(s.count, counts[k]);
    EXPECT_NEAR(s.centroid[0], centres[k][0], 0.05);
    EXPECT_NEAR(s.centroid[1], centres[k][1], 0.05);
    EXPECT_LE(s.spread, 0.1 + 1e-6);
    EXPECT_GT(s.spread, 0.0);
  }
  // The prototype is the phrase at the centre: the third of "a", the second of "b".
  EXPECT_EQ(v.symbols[0].prototype.clip, "a");
  EXPECT_EQ(v.symbols[0].prototype.start, 60);
  EXPECT_EQ(v.symbols[1].prototype.clip, "b");
  EXPECT_EQ(v.symbols[1].prototype.start, 30);
  double d = 0, second = 0;
  const float near_b[] = {9.f, 0.5f};
  EXPECT_EQ(v.symbols[v.nearest(near_b, d, second)].name, "M01");
  EXPECT_NEAR(d, std::hypot(1.0, 0.5), 0.06);
  EXPECT_GT(second, d);
}

TEST(Symbols, MoreSymbolsAskedThanPhrasesGiveOneAPhraseAtMost) {
  PhraseCodes two;
  two.latent = 1;
  two.z = {0.f, 1.f};
  two.phrases = {{"a", 0}, {"a", 30}};
  const model::Vocabulary v = learn_symbols(two, 48, 1, 30, 30);
  EXPECT_EQ(v.symbols.size(), 2u);
  PhraseCodes same = two;
  same.z = {0.5f, 0.5f};  // two phrases, one code: one symbol
  EXPECT_EQ(learn_symbols(same, 48, 1, 30, 30).symbols.size(), 1u);
}

TEST(Symbols, TheVocabularyFileReadsBackAndRefusesWhatItCannotUse) {
  const model::Vocabulary v = learn_symbols(three_clusters(), 3, 7, 30, 15);
  test::TempDir tmp;
  std::ofstream(tmp.path / "vocabulary.json") << model::to_json(v).dump();
  const model::Vocabulary back = model::load_vocabulary(tmp.path);
  ASSERT_EQ(back.symbols.size(), 3u);
  EXPECT_EQ(back.phrase_frames, 15);
  EXPECT_EQ(back.symbols[1].centroid, v.symbols[1].centroid);
  EXPECT_EQ(back.symbols[2].prototype.clip, "c");
  test::expect_input_error([&] { model::load_vocabulary(tmp.path / "nowhere"); },
                           (tmp.path / "nowhere" / "vocabulary.json").string(), "");
  nlohmann::json bad = model::to_json(v);
  bad["symbols"][1]["centroid"] = {1.0};
  const std::string file = (tmp.path / "bad.json").string();
  test::expect_input_error([&] { model::vocabulary_file_from_json(bad, file); }, file, "symbols.centroid");
  bad = model::to_json(v);
  bad["symbols"][2]["name"] = "M00";
  test::expect_input_error([&] { model::vocabulary_file_from_json(bad, file); }, file, "symbols.name");
}

}  // namespace
}  // namespace chor::train
