// The manifests name the checkpoint that danced: a run stopped before its
// first validation has only checkpoints/latest, and asked for best the verbs
// load latest (model/run_folder.hpp); generate.json and session.json say
// "latest", not the "best" that was asked for.
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "model/model.hpp"
#include "test_util.hpp"
#include "tiny_run.hpp"

namespace chor {
namespace {

namespace fs = std::filesystem;
using test::run_chor;

nlohmann::json read_json(const fs::path& file) { return nlohmann::json::parse(std::ifstream(file)); }

struct LatestOnlyRun : testing::Test {
  static void SetUpTestSuite() {
    dir = new test::TempDir;
    run = test::train_tiny_model(test::short_salsa_corpus(), dir->path / "run");
    fs::remove_all(run / "checkpoints" / "best");
    ASSERT_TRUE(fs::exists(run / "checkpoints" / "latest" / "model.safetensors"));
  }
  static void TearDownTestSuite() { delete dir; }
  static inline test::TempDir* dir = nullptr;
  static inline fs::path run;
};

TEST_F(LatestOnlyRun, TheLoadedModelSaysItReadLatest) {
  EXPECT_EQ(model::load_run(run, "best").checkpoint, "latest");
  EXPECT_EQ(model::load_run(run, "latest").checkpoint, "latest");
}

TEST_F(LatestOnlyRun, GenerateJsonRecordsLatest) {
  const fs::path out = dir->path / "generated";
  const auto r = run_chor("generate --model " + run.string() + " --prime " + test::salsa("02.bvh") +
                          ":0-120 --fps-in 60 --frames 10 --format npy -o " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(read_json(out / "generate.json").at("model").at("checkpoint"), "latest");
}

TEST_F(LatestOnlyRun, SessionJsonRecordsLatest) {
  const fs::path session = dir->path / "session";
  const auto r = run_chor("session new " + session.string() + " --model " + run.string() +
                          " --mode alternating --fps-in 60 --phrase " + test::salsa("02.bvh") + ":100-200");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(read_json(session / "session.json").at("model").at("checkpoint"), "latest");
}

}  // namespace
}  // namespace chor
