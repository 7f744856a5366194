// What the session tests share: a suite's model trained once for all its
// tests, a scratch folder per test, salsa phrases as the artist gives them,
// and a CLI call whose failure shows what chor printed.
#pragma once
#include <filesystem>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/atomic_file.hpp"
#include "generate/session.hpp"
#include "tiny_run.hpp"
#include "test_util.hpp"

namespace chor::test {

inline bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

inline generate::PhraseSource salsa_phrase(const std::string& file, std::size_t begin, std::size_t end) {
  return {salsa(file), {begin, end}, {"60"}, "cm", {}};
}

// " --fps-in 60 --phrase FILE:RANGE" for a salsa take.
inline std::string phrase_flags(const std::string& file, const std::string& range) {
  return " --fps-in 60 --phrase " + salsa(file) + ":" + range;
}

// Runs chor; a failure shows the command and what it printed.
inline testing::AssertionResult chor_ok(const std::string& args) {
  const auto r = run_chor(args);
  if (r.exit_code == 0) return testing::AssertionSuccess();
  return testing::AssertionFailure() << args << " exited " << r.exit_code << "\n" << r.output;
}

// A suite's run, trained once by its SetUpTestSuite (which makes tmp, trains
// there and calls load_model), and each test's session folder. Suite names
// itself so that each suite keeps its own model.
template <typename Suite>
struct SessionSuite : ::testing::Test {
  static void load_model(const std::filesystem::path& trained) {
    run = trained;
    model = new model::Model(model::load_run(run));
  }
  static void TearDownTestSuite() {
    delete model;
    delete tmp;
    model = nullptr;
    tmp = nullptr;
  }

  std::filesystem::path dir() const { return scratch.path / "s"; }
  std::string manifest_text() const { return read_file(dir() / "session.json"); }
  nlohmann::json manifest() const { return nlohmann::json::parse(manifest_text()); }

  static inline TempDir* tmp = nullptr;
  static inline std::filesystem::path run;
  static inline model::Model* model = nullptr;
  TempDir scratch;
};

}  // namespace chor::test
