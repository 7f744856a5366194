// The run folder as the verbs read it (model/run_folder.hpp): which
// checkpoint load_model gives, and what it says when a run has no best.
#include <algorithm>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "common/errors.hpp"
#include "model/run_folder.hpp"
#include "test_util.hpp"
#include "tiny_run.hpp"

namespace chor::model {
namespace {

namespace fs = std::filesystem;

// A run stopped before its first validation has only checkpoints/latest:
// asked for best, load_model gives latest and says so in one line naming the run.
TEST(ModelRunFolder, BestFallsBackToLatestAndSaysSoOnStderr) {
  const test::TempDir tmp;
  const fs::path run = test::train_tiny_model(test::short_salsa_corpus(), tmp.path / "run");
  testing::internal::CaptureStderr();
  const LoadedModel best = load_model(run, "best");
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "") << "a run with checkpoints/best loads it without a word";

  fs::remove_all(run / "checkpoints" / "best");
  testing::internal::CaptureStderr();
  const LoadedModel fallback = load_model(run, "best");
  const std::string said = testing::internal::GetCapturedStderr();
  const LoadedModel latest = load_model(run, "latest");
  EXPECT_TRUE(fallback.params == latest.params) << "best falls back to latest's weights";
  EXPECT_EQ(fallback.step, latest.step);
  EXPECT_EQ(best.checkpoint, "best");
  EXPECT_EQ(fallback.checkpoint, "latest") << "it says which checkpoint it read, for the manifests";
  EXPECT_EQ(latest.checkpoint, "latest");
  EXPECT_NE(said.find(run.string()), std::string::npos) << said;
  EXPECT_NE(said.find("no checkpoints/best"), std::string::npos) << said;
  EXPECT_EQ(std::count(said.begin(), said.end(), '\n'), 1) << "one line: " << said;
}

// The shipped models hold only checkpoints/best: best loads silently, and
// latest is not quietly replaced by best.
TEST(ModelRunFolder, AShippedModelLoadsItsBestAndHasNoLatest) {
  const fs::path run = fs::path(CHOR_SOURCE_DIR) / "models" / "cmu-dance";
  if (fs::exists(run / "checkpoints" / "latest")) GTEST_SKIP() << run << " now ships checkpoints/latest too";
  testing::internal::CaptureStderr();
  const LoadedModel m = load_model(run, "best");
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "");
  EXPECT_EQ(m.params.size(), m.layout.parameters);
  EXPECT_GT(m.step, 0);
  EXPECT_THROW(load_model(run, "latest"), InputError);
}

}  // namespace
}  // namespace chor::model
