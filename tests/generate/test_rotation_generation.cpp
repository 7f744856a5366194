// A model trained in rotation coordinates: what its run records, frames that
// come out on the prime's body, and the inputs it refuses.
#include <cmath>
#include <filesystem>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/atomic_file.hpp"
#include "common/errors.hpp"
#include "generate/generate.hpp"
#include "motion/bones.hpp"
#include "motion/clip_store.hpp"
#include "test_util.hpp"
#include "tiny_run.hpp"

namespace chor::generate {
namespace {

namespace fs = std::filesystem;

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

struct RotationRunTest : ::testing::Test {
  static void SetUpTestSuite() {
    tmp = new test::TempDir;
    absolute = new model::Model(model::load_run(test::train_tiny_run(tmp->path, false, Coordinates::Rotations)));
    prime = new Clip(read_prime(*absolute, test::salsa("02.bvh"), {100, 400}, test::salsa_options()));
  }
  static void TearDownTestSuite() {
    delete prime;
    delete absolute;
    delete tmp;
  }
  static inline test::TempDir* tmp = nullptr;
  static inline model::Model* absolute = nullptr;
  static inline Clip* prime = nullptr;
};

// The worst difference of any bone in any frame from the prime's median length (metres).
double worst_bone_error(const Clip& c, const std::vector<double>& reference) {
  double worst = 0;
  for (std::size_t f = 0; f < c.frames(); ++f) {
    const std::vector<double> l = bone_lengths(c.skeleton, c.frame(f));
    for (std::size_t j = 0; j < l.size(); ++j) worst = std::max(worst, std::abs(l[j] - reference[j]));
  }
  return worst;
}

TEST_F(RotationRunTest, TheRunRecordsRotationsAnd112ValuesAFrame) {
  const nlohmann::json config = read_json_file(absolute->run / "config.json");
  EXPECT_EQ(config["train"]["coordinates"], "rotations");
  EXPECT_EQ(config["train"]["model"]["input"], 112) << "4 + 6 x 18 joints with children, not 25 x 3";
  EXPECT_EQ(absolute->normalization.mean.size(), 112u);
  EXPECT_EQ(absolute->coords, Coordinates::Rotations);
}

// Absolute and delta targets: every generated frame is on the prime's body,
// and starts where the prime ends; holding bones changes nothing.
TEST_F(RotationRunTest, GeneratedFramesAreOnThePrimesBody) {
  const std::vector<double> reference = median_bone_lengths(*prime);
  const model::Model delta = model::load_run(test::train_tiny_run(tmp->path, true, Coordinates::Rotations));
  const float* last_root = prime->frame(prime->frames() - 1) + 3 * absolute->root;
  for (const model::Model* m : {static_cast<const model::Model*>(absolute), &delta}) {
    const Settings s{.frames = 60, .variations = 2, .seed = 3};
    const std::vector<Clip> free = continuations(*m, *prime, s);
    Settings held = s;
    held.hold_bones = held.rigid = true;
    const std::vector<Clip> same = continuations(*m, *prime, held);
    for (int k = 0; k < 2; ++k) {
      EXPECT_LT(worst_bone_error(free[k], reference), 1e-4) << "variation " << k + 1;
      EXPECT_LT(point_distance(free[k].frame(0) + 3 * m->root, last_root), 0.5) << "starts where the prime ends";
      EXPECT_EQ(free[k].positions, same[k].positions) << "--hold-bones and --rigid are no-ops for rotations";
    }
    EXPECT_NE(free[0].positions, free[1].positions);
  }
}

TEST_F(RotationRunTest, RefusesAPrimeWithABoneOfNoLength) {
  Clip squashed = *prime;
  const int hand = static_cast<int>(*squashed.skeleton.find("HandRight"));
  const int wrist = squashed.skeleton.parents[hand];
  for (std::size_t t = 0; t < squashed.frames(); ++t)
    for (int a = 0; a < 3; ++a) squashed.frame(t)[3 * hand + a] = squashed.frame(t)[3 * wrist + a];
  try {
    continuations(*absolute, squashed, {.frames = 2});
    FAIL() << "a hand on its wrist was encoded";
  } catch (const InputError& e) {
    EXPECT_TRUE(contains(e.field(), "WristRight-HandRight")) << e.what();
    EXPECT_TRUE(contains(e.what(), "median length")) << e.what();
  }
}

// What load_run says of `run` with `coordinates` written into its config.json.
InputError refusal(const fs::path& run, nlohmann::json config, const std::string& coordinates) {
  config["train"]["coordinates"] = coordinates;
  write_file_atomic(run / "config.json", config.dump());
  try {
    model::load_run(run);
  } catch (const InputError& e) {
    return e;
  }
  ADD_FAILURE() << "load_run read a rotations model as " << coordinates;
  return InputError("", 0, "", "");
}

TEST_F(RotationRunTest, RefusesAnUnknownCoordinatesOrAWidthThatIsNotTheCodecs) {
  const fs::path run = tmp->path / "edited";
  fs::copy(absolute->run, run, fs::copy_options::recursive);
  const nlohmann::json config = read_json_file(run / "config.json");
  const InputError unknown = refusal(run, config, "quaternions");
  EXPECT_EQ(unknown.field(), "train.coordinates");
  EXPECT_TRUE(contains(unknown.what(), "rotations")) << "it says what is accepted: " << unknown.what();
  const InputError narrow = refusal(run, config, "root-relative");  // 112 values a frame are not 25 joints x 3
  EXPECT_EQ(narrow.field(), "skeleton");
  EXPECT_TRUE(contains(narrow.what(), "112")) << narrow.what();
}

TEST(RotationTraining, RefusesACorpusWithoutRestOffsets) {
  std::vector<Clip> clips = {import_clip(test::salsa("01.bvh"), test::salsa_options())};
  Corpus corpus = build_corpus(std::move(clips), {.val_fraction = 0.2, .mode = "chunks", .seed = 1}, "kinect25");
  corpus.skeleton.rest_offsets.clear();  // as a Kinect recording's
  train::TrainConfig c;
  c.model = test::tiny_model();
  c.model.input = 112;
  c.coords = Coordinates::Rotations;
  c.steps = 1;
  test::TempDir tmp;
  try {
    train::train(corpus, "my-corpus", c, tmp.path / "run", false, [](const train::StepReport&) {});
    FAIL() << "rotations without rest offsets";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "skeleton.rest_offsets");
    EXPECT_TRUE(contains(e.what(), "my-corpus")) << e.what();
  }
  EXPECT_FALSE(fs::exists(tmp.path / "run" / "config.json")) << "nothing written";
}

}  // namespace
}  // namespace chor::generate
