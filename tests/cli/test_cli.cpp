// The chor program as a user runs it: exit codes, messages, files left behind.
#include <filesystem>
#include <sstream>

#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

#include "common/atomic_file.hpp"

#include "motion/clip_store.hpp"
#include "motion/corpus.hpp"
#include "test_util.hpp"

namespace chor {
namespace {

namespace fs = std::filesystem;
using test::run_chor;

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

// Nothing of a failed import may stay: no corpus, no temporary folder.
void expect_no_output(const test::TempDir& tmp) {
  for (const auto& e : fs::directory_iterator(tmp.path))
    EXPECT_TRUE(e.path().extension() == ".bvh" || e.path().extension() == ".csv") << "left behind: " << e.path();
}

TEST(Cli, ImportBuildsACorpusAndPrintsTheSummary) {
  test::TempDir tmp;
  const std::string salsa = test::shared_data("cmu-dance/salsa").string();
  const std::string kinect = test::shared_data("kinect-v2").string();
  const auto r = run_chor("import " + salsa + "/01.bvh " + salsa + "/02.bvh " + kinect +
                          " --fps-in salsa=60 --val-fraction 0.2 -o " + (tmp.path / "c").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(contains(r.output, "kinect25, 25 joints (75 values a frame)")) << r.output;
  EXPECT_TRUE(contains(r.output, "train")) << r.output;
  EXPECT_TRUE(contains(r.output, "validation")) << r.output;
  EXPECT_TRUE(contains(r.output, "minutes")) << r.output;
  const Corpus c = load_corpus(tmp.path / "c");
  EXPECT_EQ(c.clips.size(), 9u) << "2 BVH + 7 Kinect files, split by whole clips";
  EXPECT_DOUBLE_EQ(c.fps, 30);
  EXPECT_GT(c.frames(Split::Validation), 0u);
  // Importing again onto it needs --force.
  const auto again = run_chor("import " + salsa + "/01.bvh -o " + (tmp.path / "c").string());
  EXPECT_EQ(again.exit_code, 2);
  EXPECT_TRUE(contains(again.output, "--force")) << again.output;
}

TEST(Cli, InfoDescribesAFileAndACorpus) {
  const auto r = run_chor("info " + test::shared_data("cmu-dance/salsa/01.bvh").string() + " --fps-in 60");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(contains(r.output, "frames       2243")) << r.output;
  EXPECT_TRUE(contains(r.output, "rate         60 fps (the file says 120")) << r.output;
  EXPECT_TRUE(contains(r.output, "duration     37.38 s")) << r.output;
  EXPECT_TRUE(contains(r.output, "skeleton     57 joints")) << r.output;
  EXPECT_TRUE(contains(r.output, "bounding box")) << r.output;
  const auto k = run_chor("info " + test::shared_data("kinect-v2/Ges01_wavehand.csv").string());
  ASSERT_EQ(k.exit_code, 0) << k.output;
  EXPECT_TRUE(contains(k.output, "tracking")) << k.output;
  EXPECT_TRUE(contains(k.output, "HandTipLeft")) << k.output;
}

struct BadFile {
  const char* label;
  std::string file_name;
  std::string contents;
  std::string expected;  // part of the error line, after the file name
};

void PrintTo(const BadFile& f, std::ostream* os) { *os << f.label; }

class CliBadInput : public ::testing::TestWithParam<BadFile> {};

TEST_P(CliBadInput, ImportFailsWithOneClearLineAndWritesNothing) {
  const BadFile& c = GetParam();
  test::TempDir tmp;
  const fs::path bad = tmp.file(c.file_name, c.contents);
  const auto r = run_chor("import " + bad.string() + " -o " + (tmp.path / "corpus").string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_TRUE(contains(r.output, "chor: error: " + bad.string() + c.expected)) << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << "one line: " << r.output;
  expect_no_output(tmp);
}

const std::string kGood =
    "HIERARCHY\nROOT a\n{\n OFFSET 0 0 0\n CHANNELS 3 Xposition Yposition Zposition\n End Site\n {\n  OFFSET 0 1 0\n }\n}\n"
    "MOTION\nFrames: 2\nFrame Time: 0.1\n0 0 0\n1 1 1\n";

// A Kinect v2 CSV line: timestamp, then x, y, z, state for 25 joints.
std::string kinect_row(long ticks, const std::string& first_x = "0.1") {
  std::string row = std::to_string(ticks);
  for (int j = 0; j < 25; ++j) row += "," + (j == 0 ? first_x : std::string("0.1")) + ",0.2,2.5,2";
  return row;
}

INSTANTIATE_TEST_SUITE_P(
    Cases, CliBadInput,
    ::testing::Values(
        BadFile{"bvh_empty", "bad.bvh", "", ": empty file"},
        BadFile{"bvh_truncated", "bad.bvh", kGood.substr(0, kGood.size() - 6),
                ":14: Frames: the header says 2 frames, the file has 1"},
        BadFile{"bvh_wrong_channel_count", "bad.bvh", kGood.substr(0, kGood.size() - 6) + "1 1\n",
                ":15: frame 2: has 2 values"},
        BadFile{"bvh_non_numeric", "bad.bvh", kGood.substr(0, kGood.size() - 6) + "1 x 1\n",
                ":15: frame 2 value 2: 'x' is not a number"},
        BadFile{"bvh_nan", "bad.bvh", kGood.substr(0, kGood.size() - 6) + "1 nan 1\n",
                ":15: frame 2 value 2: 'nan' is not finite"},
        BadFile{"kinect_empty", "bad.csv", "\n\n", ": no frames"},
        BadFile{"kinect_wrong_columns", "bad.csv", kinect_row(0) + "\n" + kinect_row(333333).substr(0, 40) + "\n",
                ":2: expected 101 columns"},
        BadFile{"kinect_nan", "bad.csv", kinect_row(0, "nan") + "\n", ":1: column 2 (SpineBase.x): 'nan' is not finite"},
        BadFile{"kinect_non_numeric", "bad.csv", kinect_row(0) + "\n" + kinect_row(333333, "abc") + "\n",
                ":2: column 2 (SpineBase.x): 'abc' is not a number"}),
    [](const auto& info) { return std::string(info.param.label); });

TEST(Cli, MissingFilesAndBadParameters) {
  test::TempDir tmp;
  const std::string out = " -o " + (tmp.path / "c").string();
  auto r = run_chor("import /no/such/file.bvh" + out);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(contains(r.output, "/no/such/file.bvh: no such file or folder")) << r.output;
  const std::string good = test::shared_data("cmu-dance/standard.bvh").string();
  r = run_chor("import " + good + out + " --fps-in fast");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(contains(r.output, "--fps-in: 'fast'")) << r.output;
  r = run_chor("import " + good + out + " --val-fraction 2");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(contains(r.output, "--val-fraction")) << r.output;
  r = run_chor("import " + good + out + " --units furlong");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(contains(r.output, "unknown length unit 'furlong'")) << r.output;
  r = run_chor("import " + good + out + " --skeleton robot");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_FALSE(fs::exists(tmp.path / "c"));
  r = run_chor("info /no/such/corpus");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(contains(r.output, "/no/such/corpus")) << r.output;
  const std::string kinect_bad = tmp.file("k.csv", "123,1,2\n").string();
  r = run_chor("info " + kinect_bad);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(contains(r.output, kinect_bad + ":1:")) << r.output;
}

TEST(Cli, ABvhWithoutTheCmuJointsNeedsAMapOrNativeSkeleton) {
  test::TempDir tmp;
  const fs::path f = tmp.file("tiny.bvh", kGood);
  auto r = run_chor("import " + f.string() + " -o " + (tmp.path / "c").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(contains(r.output, "--joint-map")) << r.output;
  r = run_chor("import " + f.string() + " --skeleton native --val-fraction 0 -o " + (tmp.path / "c").string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(load_corpus(tmp.path / "c").skeleton.size(), 2u);
}

}  // namespace
}  // namespace chor

namespace chor {
namespace {

TEST(Cli, BenchPrintsOneJsonObjectPerMeasurement) {
  const auto r = test::run_chor("bench --config S --mode generate --repeats 1 --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::istringstream lines(r.output);
  std::string line;
  int rows = 0;
  while (std::getline(lines, line)) {
    const nlohmann::json j = nlohmann::json::parse(line);
    for (const char* key : {"config", "mode", "batch", "seq", "frames_per_s", "gflops", "peak_rss_mb"})
      EXPECT_TRUE(j.contains(key)) << key << " in " << line;
    EXPECT_GT(j["frames_per_s"].get<double>(), 0);
    ++rows;
  }
  EXPECT_EQ(rows, 2) << "single-stream and 16-stream generation";
  EXPECT_NE(test::run_chor("bench --config Q").exit_code, 0);
}

// A vocabulary's training steps (issue 32) are measured as chor train takes them: the VAE's.
TEST(Cli, BenchMeasuresAVocabularysTrainingSteps) {
  const auto r = test::run_chor("bench --config S --mode train --vocabulary --repeats 1 --batch 4 --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json j = nlohmann::json::parse(r.output);
  EXPECT_EQ(j["mode"], "train-vocab");
  EXPECT_GT(j["frames_per_s"].get<double>(), 0);
  EXPECT_GT(j["gflops"].get<double>(), 0);
  const auto refused = test::run_chor("bench --mode generate --vocabulary");
  EXPECT_EQ(refused.exit_code, 2) << refused.output;
  EXPECT_NE(refused.output.find("--vocabulary"), std::string::npos) << refused.output;
}

}  // namespace
}  // namespace chor

namespace chor {
namespace {

TEST(Cli, TrainWritesARunAndResumes) {
  test::TempDir tmp;
  const std::string salsa = test::shared_data("cmu-dance/salsa").string();
  const std::string corpus = (tmp.path / "c").string(), run = (tmp.path / "run").string();
  ASSERT_EQ(run_chor("import " + salsa + "/01.bvh " + salsa + "/02.bvh " + salsa + "/03.bvh --fps-in 60 -q -o " +
                     corpus).exit_code, 0);
  const std::string small = " --layers 1 --hidden 8 --mixtures 2 --seq 16 --batch 4 --val-every 10 --log-every 5";
  auto r = run_chor("train " + corpus + " -o " + run + small + " --steps 20");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(contains(r.output, "step     20/20")) << r.output;
  EXPECT_TRUE(contains(r.output, "constant velocity (eq. 7)")) << r.output;
  EXPECT_TRUE(contains(r.output, "Gaussian on the previous frame")) << r.output;
  for (const char* f : {"config.json", "log.jsonl", "metrics.json", "checkpoints/latest/model.safetensors",
                        "checkpoints/latest/optimizer.safetensors", "checkpoints/best/model.safetensors"})
    EXPECT_TRUE(fs::exists(fs::path(run) / f)) << f;
  // Training again into it needs --resume or --force; --resume continues from step 21.
  r = run_chor("train " + corpus + " -o " + run + small + " --steps 30");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_TRUE(contains(r.output, "--resume")) << r.output;
  r = run_chor("train " + corpus + " -o " + run + " --resume --steps 30");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(contains(r.output, "step     30/30")) << r.output;
  EXPECT_FALSE(contains(r.output, "step     20/30")) << "resumed, not restarted: " << r.output;
}

// --preset sets a whole recipe (chor: what measures best; paper: the paper's
// setup), and options given beside it win; an unknown preset is refused.
TEST(Cli, TrainPresetsSetTheRecipeAndGivenOptionsWin) {
  test::TempDir tmp;
  const std::string salsa = test::shared_data("cmu-dance/salsa").string();
  const std::string corpus = (tmp.path / "c").string();
  ASSERT_EQ(run_chor("import " + salsa + "/01.bvh " + salsa + "/02.bvh --fps-in 60 -q -o " + corpus).exit_code, 0);
  const std::string small = " --layers 1 --hidden 8 --seq 16 --batch 4 --steps 2 --val-every 2 -q";
  auto config_of = [&](const std::string& name, const std::string& flags) {
    const std::string run = (tmp.path / name).string();
    const auto r = run_chor("train " + corpus + " -o " + run + small + flags);
    EXPECT_EQ(r.exit_code, 0) << r.output;
    return read_json_file(fs::path(run) / "config.json").at("train");
  };
  const auto chor = config_of("chor", "");
  EXPECT_EQ(chor["coordinates"], "grounded");
  EXPECT_EQ(chor["model"]["mixtures"], 8);
  EXPECT_EQ(chor["model"]["hidden"], 8) << "--hidden given: it wins over the preset";
  const auto paper = config_of("paper", " --preset paper");
  EXPECT_EQ(paper["coordinates"], "world");
  EXPECT_EQ(paper["model"]["mixtures"], 20);
  EXPECT_EQ(paper["seq"], 16);
  const auto r = run_chor("train " + corpus + " -o " + (tmp.path / "bad").string() + small + " --preset fancy");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_TRUE(contains(r.output, "--preset: 'fancy' is not chor or paper")) << r.output;
}

TEST(Cli, TrainRefusesBadInput) {
  test::TempDir tmp;
  auto r = run_chor("train /no/such/corpus -o " + (tmp.path / "run").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(contains(r.output, "/no/such/corpus: no such corpus folder")) << r.output;
  r = run_chor("train " + test::shared_data("cmu-dance").string() + " -o " + (tmp.path / "run").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(contains(r.output, "not a chor corpus")) << r.output;
  r = run_chor("train " + (tmp.path).string() + " -o " + (tmp.path / "run").string() + " --resume");
  EXPECT_NE(r.exit_code, 0);
}

}  // namespace
}  // namespace chor
