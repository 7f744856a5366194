// Generation from a trained run: priming, sampling controls, determinism, the
// delta target, export, and chor generate's files, stream and refusals.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <tuple>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/atomic_file.hpp"
#include "common/errors.hpp"
#include "generate/generate.hpp"
#include "generate/partner.hpp"
#include "motion/bones.hpp"
#include "motion/bvh.hpp"
#include "nn/lstm_kernels.hpp"
#include "motion/clip_store.hpp"
#include "motion/floor.hpp"
#include "motion/foot_plant.hpp"
#include "motion/import.hpp"
#include "motion/kinect_csv.hpp"
#include "motion/pose.hpp"
#include "train/trainer.hpp"
#include "test_util.hpp"
#include "tiny_run.hpp"
#include "generate/allocation_counter.hpp"

namespace chor::generate {
namespace {

namespace fs = std::filesystem;
using test::run_chor;

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

using test::salsa;
using test::salsa_options;
using test::train_tiny_run;

// A generator allocates nothing per frame once its first frame is made
// (checked where allocations are counted: not under AddressSanitizer).
void expect_no_allocations_after_the_first_frame(Generator&& generator, const char* what) {
  generator.next();
  if (!test::allocations_counted()) return;
  test::count_allocations(true);
  for (int t = 0; t < 20; ++t) generator.next();
  test::count_allocations(false);
  EXPECT_EQ(test::allocations(), 0) << what;
}

struct GenerateTest : ::testing::Test {
  static void SetUpTestSuite() {
    tmp = new test::TempDir;
    run = train_tiny_run(tmp->path, true);
    model = new model::Model(model::load_run(run));
    prime = new Clip(read_prime(*model, salsa("02.bvh"), {100, 400}, salsa_options()));
  }
  static void TearDownTestSuite() {
    delete prime;
    delete model;
    delete tmp;
  }
  static std::vector<Clip> make(std::uint64_t seed, int variations = 2, nn::SamplingControls sampling = {}) {
    return continuations(*model, *prime, {.frames = 60, .variations = variations, .seed = seed, .sampling = sampling});
  }
  static inline test::TempDir* tmp = nullptr;
  static inline fs::path run;
  static inline model::Model* model = nullptr;
  static inline Clip* prime = nullptr;
};

// The model shipped in the repository works right after setup: it loads and
// continues a held-out phrase.
TEST(ShippedModel, LoadsAndContinuesAHeldOutPhrase) {
  const fs::path run = fs::path(CHOR_SOURCE_DIR) / "models" / "cmu-dance";
  const model::Model model = model::load_run(run);
  EXPECT_EQ(model.skeleton_name, "kinect25");
  EXPECT_EQ(model.network.layout.config.hidden, 256);
  const Clip prime = read_prime(model, test::shared_data("cmu-dance/indian/08.bvh"), {0, 1200}, {});
  EXPECT_EQ(prime.frames(), 300u);
  const auto clips = continuations(model, prime, {.frames = 30, .variations = 2, .seed = 1});
  ASSERT_EQ(clips.size(), 2u);
  for (const Clip& c : clips)
    for (float v : c.positions) ASSERT_TRUE(std::isfinite(v));
  EXPECT_NE(clips[0].positions, clips[1].positions);
  const nlohmann::json metrics = read_json_file(run / "metrics.json");
  // Auto-conditioning traded likelihood for long, stable generation: its
  // validation NLL (-39.0) is a little above the previous-frame Gaussian's
  // (-41.4), where the run it was fine-tuned from reached -32.8 at 6,000 steps.
  EXPECT_LT(metrics["model"]["val_nll"].get<double>(), -30);
  EXPECT_LT(fs::file_size(run / "checkpoints" / "best" / "model.safetensors"), 20u << 20) << "at most ~20 MB";
}

// The duet model shipped beside it (issue 16) is a partner model under 20 MB
// that dances a held-out leader's partner for the leader's whole length.
TEST(ShippedModel, TheDuetModelDancesWithAHeldOutLeader) {
  const fs::path run = fs::path(CHOR_SOURCE_DIR) / "models" / "salsa-duet";
  const model::Model model = model::load_run(run);
  ASSERT_TRUE(model.partner);
  EXPECT_FALSE(model.partner->leader_zeroed);
  EXPECT_EQ(read_json_file(run / "config.json").at("kind"), "partner");
  EXPECT_LT(fs::file_size(run / "checkpoints" / "best" / "model.safetensors"), 20u << 20) << "at most 20 MB";
  ImportOptions sixty;  // CMU's salsa files say 120 fps; they hold 60
  sixty.fps_in = {parse_fps_override("60")};
  const Clip leader = read_prime(model, test::shared_data("cmu-dance/salsa/02.bvh"), {0, 240}, sixty);
  ASSERT_EQ(leader.frames(), 120u);
  const std::vector<Clip> partners = generate::partners(model, leader, facing_start(leader, 30), {.variations = 2});
  ASSERT_EQ(partners.size(), 2u);
  for (const Clip& p : partners) {
    ASSERT_EQ(p.frames(), leader.frames());
    for (float v : p.positions) ASSERT_TRUE(std::isfinite(v));
  }
  EXPECT_NE(partners[0].positions, partners[1].positions);
}

// What a minute of generated dance looks like, frame by frame.
struct Minute {
  double lowest_head_m = 1e9;   // the head above the root, at its lowest
  double bone_deviation_m = 0;  // mean over frames and bones, against the prime's median lengths
  double slowest_second_mps = 1e9, mean_speed_mps = 0;
  double jerk_mps3 = 0;         // mean over frames and joints of |third difference| * fps^3
};

Minute measure_minute(const model::Model& model, const Clip& prime, const Clip& c) {
  Minute m;
  const std::vector<double> lengths = median_bone_lengths(prime);
  const int head = static_cast<int>(*model.skeleton.find("Head"));
  for (std::size_t f = 0; f < c.frames(); ++f) {
    m.lowest_head_m = std::min<double>(m.lowest_head_m, c.frame(f)[3 * head + 1] - c.frame(f)[3 * model.root + 1]);
    const std::vector<double> l = bone_lengths(c.skeleton, c.frame(f));
    for (std::size_t j = 0; j < l.size(); ++j) m.bone_deviation_m += std::abs(l[j] - lengths[j]) / (l.size() - 1.0);
  }
  m.bone_deviation_m /= static_cast<double>(c.frames());
  for (std::size_t s = 30; s < c.frames(); s += 30) {
    double speed = 0;
    for (std::size_t f = s - 29; f <= s; ++f)
      for (std::size_t j = 0; j < 25; ++j) speed += point_distance(c.frame(f) + 3 * j, c.frame(f - 1) + 3 * j) * 30 / (30.0 * 25);
    m.slowest_second_mps = std::min(m.slowest_second_mps, speed);
    m.mean_speed_mps += speed / static_cast<double>(c.frames() / 30);
  }
  for (std::size_t f = 3; f < c.frames(); ++f)
    for (std::size_t j = 0; j < 75; j += 3) {
      double d2 = 0;
      for (int a = 0; a < 3; ++a) {
        const double d3 = c.frame(f)[j + a] - 3 * c.frame(f - 1)[j + a] + 3 * c.frame(f - 2)[j + a] - c.frame(f - 3)[j + a];
        d2 += d3 * d3;
      }
      m.jerk_mps3 += std::sqrt(d2) * 27000 / (25.0 * static_cast<double>(c.frames() - 3));
    }
  return m;
}

// The default model (grounded, auto-conditioned) keeps a standing,
// moving dancer even with the paper's plain sampling: a minute from a
// held-out phrase, checked every frame.
TEST(ShippedModel, PlainSamplingStaysUprightAndMoving) {
  const model::Model model = model::load_run(fs::path(CHOR_SOURCE_DIR) / "models" / "cmu-dance");
  EXPECT_EQ(model.coords, Coordinates::Grounded);
  const Clip prime = read_prime(model, test::shared_data("cmu-dance/indian/08.bvh"), {0, 1200}, {});
  const Minute m = measure_minute(model, prime, continuations(model, prime, {.frames = 1800, .seed = 1})[0]);
  EXPECT_GT(m.lowest_head_m, 0.3) << "the head sank";
  EXPECT_LT(m.bone_deviation_m, 0.05) << "mean bone deviation (m)";
  EXPECT_GT(m.slowest_second_mps, 0.1) << "mean joint speed of the stillest second (m/s): it never freezes";
}

// A newcomer's first continuation, as chor generate and the studio make it
// (the verbs' default sampling), from the default model: upright, on the
// prime's body, moving at a dancer's pace and about as smoothly (real dance
// here: 0.64 m/s, jerk about 240 m/s^3).
TEST(ShippedModel, TheDefaultModelsFirstMinuteIsUprightOnItsBodyAndDancing) {
  const model::Model model = model::load_run(fs::path(CHOR_SOURCE_DIR) / "models" / "cmu-dance");
  const Clip prime = read_prime(model, test::shared_data("cmu-dance/indian/08.bvh"), {0, 1200}, {});
  const Settings verbs{.frames = 1800, .seed = 1, .sampling = verb_sampling(),
                       .rigid = kDefaultRigid, .plant_feet = kDefaultPlantFeet};
  const Minute m = measure_minute(model, prime, continuations(model, prime, verbs)[0]);
  EXPECT_GT(m.lowest_head_m, 0.3) << "the head sank";
  EXPECT_LT(m.bone_deviation_m, 0.001) << "mean bone deviation (m)";
  EXPECT_GT(m.slowest_second_mps, 0.05) << "it never freezes";
  EXPECT_GT(m.mean_speed_mps, 0.3);
  EXPECT_LT(m.mean_speed_mps, 1.5);
  EXPECT_LT(m.jerk_mps3, 1000) << "independent draws jerk at 3,000 and more";
}

// A 3-s prime whose hand happens to flex would leave the hand free to fold
// under --rigid; the default model's run says which joints its training dance
// keeps straight, so the wrist-to-fingertip distance stays the rest shape's
// every frame.
TEST(ShippedModel, RigidKeepsTheTrainingDancesStraightJointsFromAShortPrime) {
  const model::Model model = model::load_run(fs::path(CHOR_SOURCE_DIR) / "models" / "cmu-dance");
  const Clip prime = read_prime(model, test::shared_data("cmu-dance/indian/08.bvh"), {0, 360}, {});
  ASSERT_EQ(prime.frames(), 90u);
  const int hand = static_cast<int>(*model.skeleton.find("HandRight"));
  ASSERT_FALSE(model.stiff_joints.empty());
  EXPECT_TRUE(model.stiff_joints[hand]);
  EXPECT_FALSE(stiff_joints(prime)[hand]) << "this prime alone bends the right hand";
  const int wrist = static_cast<int>(*model.skeleton.find("WristRight"));
  const int tip = static_cast<int>(*model.skeleton.find("HandTipRight"));
  const std::vector<Vec3> rest = rest_offsets_at_clip_lengths(prime);
  const Vec3 span{rest[hand][0] + rest[tip][0], rest[hand][1] + rest[tip][1], rest[hand][2] + rest[tip][2]};
  const double straight = std::hypot(span[0], span[1], span[2]);
  const Clip c = continuations(model, prime, {.frames = 300, .seed = 1, .sampling = {.noise_frames = 12},
                                              .rigid = true})[0];
  for (std::size_t f = 0; f < c.frames(); ++f)
    ASSERT_NEAR(point_distance(c.frame(f) + 3 * wrist, c.frame(f) + 3 * tip), straight, 1e-4) << "frame " << f;
}

TEST_F(GenerateTest, LoadsTheRunsSkeletonRateAndNormalization) {
  EXPECT_EQ(model->skeleton_name, "kinect25");
  EXPECT_TRUE(model->skeleton.same_joints(kinect25_skeleton()));
  EXPECT_FALSE(model->skeleton.rest_offsets.empty()) << "retargeted from CMU, so with rest offsets";
  EXPECT_DOUBLE_EQ(model->fps, 30);
  EXPECT_EQ(model->normalization.mean.size(), 75u);
  EXPECT_TRUE(model->network.layout.config.delta);
  EXPECT_EQ(prime->frames(), 150u) << "frames 100-400 of a 60 fps file, at 30 fps";
}

TEST_F(GenerateTest, ClipsHaveTheFramesSkeletonAndRateAsked) {
  const std::vector<Clip> clips = make(1, 3);
  ASSERT_EQ(clips.size(), 3u);
  for (const Clip& c : clips) {
    EXPECT_EQ(c.frames(), 60u);
    EXPECT_TRUE(c.skeleton.same_joints(model->skeleton));
    EXPECT_EQ(c.skeleton.rest_offsets, model->skeleton.rest_offsets);
    EXPECT_DOUBLE_EQ(c.fps, 30);
    for (float v : c.positions) ASSERT_TRUE(std::isfinite(v));
  }
  EXPECT_EQ(clips[0].name, "02-var1");
  const auto with_prime = continuations(*model, *prime, {.frames = 10, .include_prime = true});
  ASSERT_EQ(with_prime[0].frames(), prime->frames() + 10);
  EXPECT_TRUE(std::equal(prime->positions.begin(), prime->positions.end(), with_prime[0].positions.begin()));
}

TEST_F(GenerateTest, TheSameSeedGivesTheSameDance) {
  const auto a = make(7), b = make(7);
  for (std::size_t k = 0; k < a.size(); ++k) EXPECT_EQ(a[k].positions, b[k].positions) << "variation " << k + 1;
}

TEST_F(GenerateTest, SeedsAndVariationsDiffer) {
  const auto a = make(7), b = make(8);
  EXPECT_NE(a[0].positions, b[0].positions);
  EXPECT_NE(a[0].positions, a[1].positions) << "variations of one seed";
  EXPECT_NE(variation_seed(7, 0), variation_seed(7, 1));
  EXPECT_NE(variation_seed(7, 1), variation_seed(8, 0));
}

TEST_F(GenerateTest, MostLikelyModeIgnoresTheSeed) {
  const auto a = make(1, 2, {.most_likely = true}), b = make(99, 2, {.most_likely = true});
  EXPECT_EQ(a[0].positions, b[0].positions);
  EXPECT_EQ(a[0].positions, a[1].positions) << "every variation takes the same means";
  EXPECT_NE(a[0].positions, make(1, 1)[0].positions) << "unbiased sampling does differ";
}

TEST_F(GenerateTest, FramesAfterTheFirstAllocateNothing) {
  if (!test::allocations_counted()) GTEST_SKIP() << "allocations are not counted under AddressSanitizer";
  Generator generator(*model, *prime, {.variations = 3, .seed = 1});
  generator.next();  // sizes the workspace for 3 streams
  test::count_allocations(true);
  for (int t = 0; t < 50; ++t) generator.next();
  test::count_allocations(false);
  EXPECT_EQ(test::allocations(), 0);
  EXPECT_EQ(generator.frames_generated(), 51);
}

// --hold-bones: every frame comes out (and is fed back) on the prime's median
// bone lengths; without it the tiny model's bones drift.
TEST_F(GenerateTest, HeldBonesKeepThePrimesLengthsEveryFrame) {
  const std::vector<double> reference = median_bone_lengths(*prime);
  auto worst_deviation = [&](const Clip& c) {
    double worst = 0;
    for (std::size_t f = 0; f < c.frames(); ++f) {
      const std::vector<double> lengths = bone_lengths(c.skeleton, c.positions.data() + f * 75);
      for (std::size_t j = 0; j < lengths.size(); ++j) worst = std::max(worst, std::abs(lengths[j] - reference[j]));
    }
    return worst;
  };
  const auto held = continuations(*model, *prime, {.frames = 200, .variations = 2, .seed = 3, .hold_bones = true});
  const auto free = continuations(*model, *prime, {.frames = 200, .variations = 2, .seed = 3});
  for (int k = 0; k < 2; ++k) {
    EXPECT_LT(worst_deviation(held[k]), 1e-4) << "variation " << k + 1;
    EXPECT_GT(worst_deviation(free[k]), 0.01) << "variation " << k + 1;
    EXPECT_NE(held[k].positions, free[k].positions);
  }
  expect_no_allocations_after_the_first_frame(Generator(*model, *prime, {.seed = 1, .hold_bones = true}),
                                               "holding the bones allocates nothing per frame");
}

// --rigid: every frame is the prime's rigid body posed (rotations solved,
// then forward kinematics), so bones and the joints hung on one parent (the
// hips from the pelvis, the shoulders and neck from the spine) keep their
// distances: the rest shape's at the prime's bone lengths.
TEST_F(GenerateTest, RigidFramesKeepThePrimesBodyEveryFrame) {
  const Skeleton& s = prime->skeleton;
  const std::vector<Vec3> rest = rest_offsets_at_clip_lengths(*prime);
  auto distance = [](const float* f, int a, int b) {
    double d2 = 0;
    for (int k = 0; k < 3; ++k) d2 += (f[3 * a + k] - f[3 * b + k]) * (f[3 * a + k] - f[3 * b + k]);
    return std::sqrt(d2);
  };
  // Pairs (a, b) with their rest distance: bones, and siblings under one parent.
  std::vector<std::tuple<int, int, double>> rigid;
  for (std::size_t j = 0; j < s.size(); ++j) {
    if (s.parents[j] < 0) continue;
    rigid.emplace_back(s.parents[j], static_cast<int>(j), std::hypot(rest[j][0], rest[j][1], rest[j][2]));
    for (std::size_t k = j + 1; k < s.size(); ++k)
      if (s.parents[k] == s.parents[j])
        rigid.emplace_back(static_cast<int>(j), static_cast<int>(k),
                           std::hypot(rest[j][0] - rest[k][0], rest[j][1] - rest[k][1], rest[j][2] - rest[k][2]));
  }
  const int hip_l = static_cast<int>(*s.find("HipLeft")), hip_r = static_cast<int>(*s.find("HipRight"));
  ASSERT_TRUE(std::any_of(rigid.begin(), rigid.end(), [&](const auto& p) {
    return std::get<0>(p) == hip_l && std::get<1>(p) == hip_r;
  })) << "the pelvis is one of the rigid pairs";
  auto worst_stretch = [&](const Clip& c) {
    double worst = 0;
    for (std::size_t f = 0; f < c.frames(); ++f)
      for (const auto& [a, b, d] : rigid) worst = std::max(worst, std::abs(distance(c.frame(f), a, b) - d));
    return worst;
  };
  const auto held = continuations(*model, *prime, {.frames = 200, .variations = 2, .seed = 3, .rigid = true});
  const auto free = continuations(*model, *prime, {.frames = 200, .variations = 2, .seed = 3});
  for (int k = 0; k < 2; ++k) {
    EXPECT_LT(worst_stretch(held[k]), 1e-4) << "variation " << k + 1;
    EXPECT_GT(worst_stretch(free[k]), 0.01) << "variation " << k + 1;
  }
  expect_no_allocations_after_the_first_frame(Generator(*model, *prime, {.seed = 1, .rigid = true}),
                                               "the rigid projection allocates nothing per frame");
}

// --plant-feet: foot joints on the floor through a step stay where they
// stood, the leg bent to them as far as it reaches. So planting a planted
// stream again, frame by frame from the prime (the floor following its feet
// as the generator's did), moves next to nothing; without it the tiny
// model's feet slide, and planting moves them. (Both on the rigid body: the tiny model's
// own legs stretch to metres. Kinect25's legs: hip, knee, ankle at 12-14 and 16-18.)
TEST_F(GenerateTest, PlantedFeetDoNotSlide) {
  // Whether the leg from hip h (then its knee and ankle) is bent: a straight
  // leg whose foot could not reach stops short of it, and planting that again may move it.
  auto bent = [](const float* f, int h) {
    const auto length = [f](int p, int q) {
      return std::hypot(f[3 * p] - f[3 * q], f[3 * p + 1] - f[3 * q + 1], f[3 * p + 2] - f[3 * q + 2]);
    };
    return length(h, h + 2) < length(h, h + 1) + length(h + 1, h + 2) - 1e-3;
  };
  // Steps with a foot joint on the floor through them, and those, legs bent, that planting again moves (over 0.1 mm).
  auto replanted = [&](const Clip& c) {
    FootPlant again(*prime);
    std::pair<int, int> steps{0, 0};
    std::vector<float> previous(prime->frame(prime->frames() - 1), prime->frame(prime->frames() - 1) + 75), frame;
    for (std::size_t t = 0; t < c.frames(); ++t) {
      frame.assign(c.frame(t), c.frame(t) + 75);
      steps.first += again.plant(previous.data(), frame.data());
      double moved = 0;  // over the floor: planting again may also raise the body onto the ground by a hair
      for (int j : again.joints())
        moved = std::max(moved, std::hypot(double{frame[3 * j] - c.frame(t)[3 * j]},
                                           double{frame[3 * j + 2] - c.frame(t)[3 * j + 2]}));
      steps.second += moved > 1e-4 && bent(c.frame(t), 12) && bent(c.frame(t), 16);
      previous.assign(c.frame(t), c.frame(t) + 75);
    }
    return steps;
  };
  const auto planted =
      continuations(*model, *prime, {.frames = 200, .variations = 2, .seed = 3, .rigid = true, .plant_feet = true});
  const auto free = continuations(*model, *prime, {.frames = 200, .variations = 2, .seed = 3, .rigid = true});
  for (int k = 0; k < 2; ++k) {
    const auto p = replanted(planted[k]), f = replanted(free[k]);
    fmt::print("  variation {}: {} steps on the floor, {} moved planting again; unplanted, {} moved\n", k + 1, p.first,
               p.second, f.second);
    EXPECT_GT(p.first, 10) << "variation " << k + 1;
    // A few may move: a straight leg's foot changes height, and the body
    // (raised onto the ground by its feet's floor) then differs by a hair, so
    // a foot at the floor's edge counts as on it in one pass and not in the other.
    EXPECT_LT(p.second * 5, p.first) << "variation " << k + 1;
    EXPECT_GT(f.second, 5 * std::max(p.second, 4)) << "variation " << k + 1;
  }
  expect_no_allocations_after_the_first_frame(Generator(*model, *prime, {.seed = 1, .plant_feet = true}),
                                               "planting the feet allocates nothing per frame");
}

// A run names the joints its training dance keeps straight (config.json's
// stiff_joints, pose.hpp's stiff_joints over the training clips). Runs written
// before it load with none (--rigid then asks the prime); a name the skeleton
// lacks is refused, naming the field.
TEST_F(GenerateTest, TheRunNamesTheJointsItsTrainingDanceKeepsStraight) {
  std::vector<Clip> clips = {import_clip(salsa("01.bvh"), salsa_options())};
  const Corpus corpus = build_corpus(std::move(clips), {.val_fraction = 0.2, .mode = "chunks", .seed = 1}, "kinect25");
  std::vector<const Clip*> training;
  for (const CorpusClip& c : corpus.clips)
    if (c.split == Split::Train) training.push_back(&c.clip);
  ASSERT_EQ(training.size(), 1u);
  const std::vector<bool> expected = stiff_joints(training);
  EXPECT_EQ(model->stiff_joints, expected);
  EXPECT_TRUE(model->stiff_joints[*model->skeleton.find("HandLeft")]) << "a CMU dancer's hand does not bend";
  EXPECT_FALSE(model->stiff_joints[*model->skeleton.find("KneeLeft")]);

  const fs::path old_run = tmp->path / "old-run";
  fs::copy(run, old_run, fs::copy_options::recursive);
  nlohmann::json config = read_json_file(run / "config.json");
  config.erase("stiff_joints");
  write_file_atomic(old_run / "config.json", config.dump());
  EXPECT_TRUE(model::load_run(old_run).stiff_joints.empty());
  config["stiff_joints"] = {"HandLeft", "Tail"};
  write_file_atomic(old_run / "config.json", config.dump());
  try {
    model::load_run(old_run);
    ADD_FAILURE() << "a stiff joint the skeleton lacks";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "stiff_joints");
    EXPECT_TRUE(contains(e.what(), "Tail")) << e.what();
  }
}

// --noise-frames: the same seed gives the same dance, the draws differ from
// independent ones, and a stream allocates nothing per frame.
TEST_F(GenerateTest, CorrelatedNoiseIsReproducibleAndAllocatesNothingPerFrame) {
  const nn::SamplingControls smooth{.noise_frames = 12};
  EXPECT_EQ(make(5, 2, smooth)[1].positions, make(5, 2, smooth)[1].positions);
  EXPECT_NE(make(5, 2, smooth)[0].positions, make(5, 2)[0].positions);
  expect_no_allocations_after_the_first_frame(Generator(*model, *prime, {.variations = 2, .seed = 1, .sampling = smooth}),
                                               "correlated noise allocates nothing per frame");
}

TEST_F(GenerateTest, ControlsNarrowTheDraws) {
  // sigma scale 0 and temperature near 0 take the heaviest component's mean: the most likely mode.
  const auto narrow = make(3, 1, {.temperature = 1e-6, .sigma_scale = 0});
  EXPECT_EQ(narrow[0].positions, make(4, 1, {.most_likely = true})[0].positions);
}

// --sigma-schedule: a factor on the widths that follows its keys frame by
// frame. A flat schedule is no schedule, factor 0 is --sigma-scale 0 (the
// means), and a schedule that falls to 0 after a second leaves the first
// second's frames as they were.
TEST_F(GenerateTest, TheSigmaScheduleScalesTheWidthsFrameByFrame) {
  using Keys = std::vector<nn::SigmaKey>;
  const auto plain = make(3, 1)[0].positions;
  EXPECT_EQ(make(3, 1, {.sigma_schedule = Keys{{0, 1}, {100, 1}}})[0].positions, plain);
  EXPECT_EQ(make(3, 1, {.sigma_schedule = Keys{{0, 0}}})[0].positions, make(3, 1, {.sigma_scale = 0})[0].positions);
  const auto falling = make(3, 1, {.sigma_schedule = Keys{{0.5, 1}, {1, 0}}})[0].positions;
  const std::size_t second = static_cast<std::size_t>(model->fps) * 75;  // the first 30 frames
  ASSERT_EQ(falling.size(), plain.size());
  EXPECT_TRUE(std::equal(plain.begin(), plain.begin() + second / 2, falling.begin()))
      << "factor 1 up to 0.5 s: the same draws";
  EXPECT_NE(std::vector<float>(plain.begin() + second / 2, plain.begin() + second),
            std::vector<float>(falling.begin() + second / 2, falling.begin() + second))
      << "narrower from 0.5 s on";
  expect_no_allocations_after_the_first_frame(Generator(*model, *prime, {.variations = 2, .seed = 1, .sampling = {.sigma_schedule = Keys{{0, 1}, {1, 0}}}}),
                                              "a schedule allocates nothing per frame");
}

TEST(SigmaSchedule, ParsesKeysAndRefusesBadOnes) {
  EXPECT_EQ(parse_sigma_schedule("0:0.8,10:1,600:1.1").keys,
            (std::vector<nn::SigmaKey>{{0, 0.8}, {10, 1}, {600, 1.1}}));
  EXPECT_FALSE(parse_sigma_schedule("0:0.8,10:1").repeat);
  EXPECT_TRUE(parse_sigma_schedule("0:0.8,10:1,repeat").repeat);
  EXPECT_TRUE(parse_sigma_schedule("").keys.empty());
  for (const char* bad : {"1", "a:1", "1:b", "1:1,", "0:1,0:2", "-1:1", "0:-1", "0:11", "0:nan", "1:1x", "repeat",
                          "repeat,0:1", "0:1,repeat,5:1"})
    EXPECT_THROW(parse_sigma_schedule(bad), ParameterError) << bad;
  EXPECT_EQ(nn::sigma_factor_at({}, 5), 1);
  const std::vector<nn::SigmaKey> keys{{10, 0.5}, {20, 1.5}};
  EXPECT_EQ(nn::sigma_factor_at(keys, 0), 0.5) << "held before the first key";
  EXPECT_DOUBLE_EQ(nn::sigma_factor_at(keys, 12.5), 0.75) << "linear between keys";
  EXPECT_EQ(nn::sigma_factor_at(keys, 99), 1.5) << "held after the last";
  EXPECT_DOUBLE_EQ(nn::sigma_factor_at(keys, 32.5, true), 0.75) << "repeating every 20 s: 32.5 s is 12.5 s";
  const SigmaSchedule breathing = default_sigma_schedule();
  EXPECT_TRUE(breathing.repeat);
  EXPECT_DOUBLE_EQ(nn::sigma_factor_at(breathing.keys, 615, true), 1.1) << "the verbs' widths peak every 30 s";
  EXPECT_DOUBLE_EQ(nn::sigma_factor_at(breathing.keys, 600, true), 0.95);
}

// The first generated frame from the network's own reading of the prime, done by hand.
std::vector<float> first_frame_by_hand(const model::Model& m, const Clip& prime) {
  const nn::ModelLayout& L = m.network.layout;
  const auto& mean = m.normalization.mean;
  const auto& spread = m.normalization.std;
  std::vector<float> x = encode_clip(m.coords, prime);
  for (std::size_t i = 0; i < x.size(); ++i) x[i] = (x[i] - mean[i % 75]) / spread[i % 75];
  nn::ModelWorkspace<float> ws;
  nn::model_forward<float>(L, m.network.params.data(), x.data(), static_cast<int>(prime.frames()), 1, ws, nullptr);
  std::mt19937_64 unused(0);
  std::vector<float> draw(75), feature(75), out(75);
  nn::sample_frame(L.head, ws.z.data() + (prime.frames() - 1) * L.head.outputs(), {.most_likely = true}, unused,
                   draw.data());
  const float* last = x.data() + (prime.frames() - 1) * 75;
  for (int d = 0; d < 75; ++d) feature[d] = ((L.config.delta ? last[d] : 0.f) + draw[d]) * spread[d] + mean[d];
  decode_frame(m.coords, m.root, 25, feature.data(), prime.frame(prime.frames() - 1) + 3 * m.root, out.data());
  return out;
}

TEST_F(GenerateTest, DeltaSamplesMoveFromTheCurrentFrameAbsoluteOnesReplaceIt) {
  const model::Model absolute = model::load_run(train_tiny_run(tmp->path, false));
  const model::Model relative = model::load_run(train_tiny_run(tmp->path, false, Coordinates::RootRelative));
  const model::Model relative_delta = model::load_run(train_tiny_run(tmp->path, true, Coordinates::RootRelative));
  EXPECT_EQ(relative.coords, Coordinates::RootRelative);
  EXPECT_EQ(model->coords, Coordinates::World);
  // The network reads the prime stood on its own floor, and its frame comes back up by as much (issue 29).
  const double lift = *floor_height(*prime);
  Clip floored = *prime;
  raise(floored, -lift);
  for (const model::Model* m : {static_cast<const model::Model*>(model), &absolute, &relative, &relative_delta}) {
    const auto clips = continuations(*m, *prime, {.frames = 1, .sampling = {.most_likely = true}});
    std::vector<float> want = first_frame_by_hand(*m, floored);
    for (int d = 1; d < 75; d += 3) want[d] = static_cast<float>(want[d] + lift);
    for (int d = 0; d < 75; ++d)
      ASSERT_NEAR(clips[0].positions[d], want[d], 1e-4)
          << (m->network.layout.config.delta ? "delta " : "absolute ") << to_string(m->coords);
  }
}

// A root-relative model's frames are decoded to positions: the dancer stays
// where the prime left off, every joint near the root, with bones held too.
TEST_F(GenerateTest, RootRelativeFramesComeOutAsPositionsWhereThePrimeEnds) {
  const model::Model relative = model::load_run(train_tiny_run(tmp->path, false, Coordinates::RootRelative));
  const float* last_root = prime->frame(prime->frames() - 1) + 3 * relative.root;
  for (bool hold : {false, true}) {
    const auto clips = continuations(relative, *prime, {.frames = 200, .variations = 2, .seed = 3, .hold_bones = hold});
    for (const Clip& c : clips) {
      const float* root = c.frame(0) + 3 * relative.root;
      EXPECT_LT(point_distance(root, last_root), 0.5) << "the first frame starts where the prime ends";
      for (std::size_t f = 0; f < c.frames(); ++f)
        for (std::size_t j = 0; j < 25; ++j)
          ASSERT_LT(point_distance(c.frame(f) + 3 * j, c.frame(f) + 3 * relative.root), 3.0)
              << "frame " << f << " joint " << j << (hold ? " held" : "");
    }
  }
}

TEST_F(GenerateTest, GeneratedPositionsExportToBvhOnTheirOwnMedianBones) {
  const Clip clip = make(5, 1)[0];  // sampled raw: its bones stretch from frame to frame
  const std::string text = format_bvh(clip_to_bvh(clip));
  const Clip once = bvh_to_clip(parse_bvh(text, "gen.bvh"), {}, "gen.bvh");
  // One body for the whole file: each bone its median length over the clip, whatever one frame says.
  const std::vector<double> lengths = median_bone_lengths(clip);
  for (auto [p, c] : clip.skeleton.bones()) {
    const auto bp = once.skeleton.find(clip.skeleton.names[p]), bc = once.skeleton.find(clip.skeleton.names[c]);
    for (std::size_t t = 0; t < once.frames(); ++t)
      ASSERT_NEAR(joint_distance(once, t, static_cast<int>(*bp), static_cast<int>(*bc)), lengths[c], 1e-4);
  }
  // Read back, the positions are consistent: a second pass moves no joint by 1 cm.
  const Clip twice =
      bvh_to_clip(parse_bvh(format_bvh(clip_to_bvh(once)), "gen2.bvh"), {}, "gen2.bvh");
  double worst = 0, first = 0;
  for (std::size_t j = 0; j < clip.joints(); ++j) {
    const std::size_t i = *once.skeleton.find(clip.skeleton.names[j]);
    for (std::size_t t = 0; t < clip.frames(); ++t)
      for (int k = 0; k < 3; ++k) {
        worst = std::max(worst, static_cast<double>(std::abs(once.frame(t)[i * 3 + k] - twice.frame(t)[i * 3 + k])));
        first = std::max(first, static_cast<double>(std::abs(clip.frame(t)[j * 3 + k] - once.frame(t)[i * 3 + k])));
      }
  }
  EXPECT_LT(worst, 0.01);
  std::cout << "generated -> BVH: max joint move " << first * 100 << " cm (bones set to their medians); again: "
            << worst * 100 << " cm\n";
}

// A generation on the prime's rigid body (--rigid, the verbs' default) is its
// BVH: the file's bones are the clip's, so Blender and chor read back the
// positions the numpy file holds.
TEST_F(GenerateTest, ARigidGenerationsBvhHoldsItsPositions) {
  const Clip clip = continuations(*model, *prime, {.frames = 60, .variations = 1, .seed = 5, .rigid = true})[0];
  const Clip back = bvh_to_clip(parse_bvh(format_bvh(clip_to_bvh(clip)), "gen.bvh"), {}, "gen.bvh");
  double worst = 0;
  for (std::size_t j = 0; j < clip.joints(); ++j) {
    const std::size_t i = *back.skeleton.find(clip.skeleton.names[j]);
    for (std::size_t t = 0; t < clip.frames(); ++t)
      worst = std::max(worst, point_distance(clip.frame(t) + j * 3, back.frame(t) + i * 3));
  }
  EXPECT_LT(worst, 1e-5) << "metres";
  std::cout << fmt::format("rigid generation -> BVH -> positions: largest joint move {:.4f} mm\n", worst * 1000);
}

TEST_F(GenerateTest, RefusesShortPrimesForeignSkeletonsAndRangesOutsideTheFile) {
  EXPECT_THROW(read_prime(*model, salsa("02.bvh"), {0, 1}, salsa_options()), InputError) << "one frame";
  EXPECT_THROW(read_prime(*model, salsa("02.bvh"), {0, 99999}, salsa_options()), ParameterError);
  EXPECT_THROW(read_prime(*model, salsa("02.bvh"), {500, 400}, salsa_options()), ParameterError);
  Clip stick;
  stick.name = "stick";
  stick.skeleton = {{"a", "b"}, {-1, 0}, {}};
  stick.positions.assign(10 * 2 * 3, 0.5f);
  try {
    conform_prime(*model, stick, {});
    ADD_FAILURE() << "a two-joint prime on a kinect25 model";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "skeleton");
    EXPECT_TRUE(contains(e.what(), "--joint-map")) << e.what();
  }
  EXPECT_THROW(continuations(*model, *prime, {.frames = 0}), ParameterError);
  EXPECT_THROW(continuations(*model, *prime, {.sampling = {.temperature = 0}}), ParameterError);
  EXPECT_THROW(model::load_run(tmp->path / "nothing-here"), InputError);
}

// ---------------------------------------------------------------- chor generate

std::string read_text(const fs::path& p) { return read_file(p); }

TEST_F(GenerateTest, CliWritesEveryFormatAndTheSameFilesForTheSameSeed) {
  test::TempDir out;
  const std::string base = "generate --model " + run.string() + " --prime " + salsa("02.bvh") +
                           ":100-400 --fps-in 60 --frames 45 --variations 2 --format bvh,csv,npy -q ";
  auto r = run_chor(base + "--seed 3 -o " + (out.path / "a").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(contains(r.output, "wrote 2 variation(s) x 45 frames")) << r.output;
  EXPECT_TRUE(contains(r.output, "x real time")) << r.output;
  for (const char* f : {"02-var1.bvh", "02-var1.csv", "02-var1.npy", "02-var1.json", "02-var2.bvh", "generate.json"})
    EXPECT_TRUE(fs::exists(out.path / "a" / f)) << f;
  const nlohmann::json manifest = nlohmann::json::parse(read_text(out.path / "a" / "generate.json"));
  EXPECT_EQ(manifest["format"], "chor.generation");
  EXPECT_EQ(manifest["seed"], 3);
  EXPECT_EQ(manifest["prime"]["frames"], 150);
  EXPECT_EQ(manifest["variations"].size(), 2u);
  EXPECT_EQ(load_clip(out.path / "a" / "02-var1.json").frames(), 45u);
  EXPECT_EQ(read_bvh(out.path / "a" / "02-var1.bvh").frames(), 45u);
  EXPECT_EQ(read_kinect_csv(out.path / "a" / "02-var2.csv").frames(), 45u);
  ASSERT_EQ(run_chor(base + "--seed 3 -o " + (out.path / "b").string()).exit_code, 0);
  ASSERT_EQ(run_chor(base + "--seed 4 -o " + (out.path / "c").string()).exit_code, 0);
  for (const char* f : {"02-var1.npy", "02-var2.bvh", "02-var2.csv"})
    EXPECT_EQ(read_text(out.path / "a" / f), read_text(out.path / "b" / f)) << f;
  EXPECT_NE(read_text(out.path / "a" / "02-var1.npy"), read_text(out.path / "c" / "02-var1.npy"));
}

// --bf16 runs the bfloat16 products (recorded in the manifest) and lands near
// the float32 dance in most-likely mode, a little off it.
TEST_F(GenerateTest, CliBfloat16MostLikelyStaysNearFloat32) {
  if (!nn::kernels::bf16_available()) GTEST_SKIP() << "this CPU has no AVX512_BF16";
  test::TempDir out;
  const std::string base = "generate --model " + run.string() + " --prime " + salsa("02.bvh") +
                           ":100-400 --fps-in 60 --frames 10 --most-likely --format npy -q ";
  ASSERT_EQ(run_chor(base + "-o " + (out.path / "f32").string()).exit_code, 0);
  auto r = run_chor(base + "--bf16 -o " + (out.path / "bf16").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json manifest = nlohmann::json::parse(read_text(out.path / "bf16" / "generate.json"));
  EXPECT_EQ(manifest["precision"], "bf16");
  const Clip a = load_clip(out.path / "f32" / "02-var1.json"), b = load_clip(out.path / "bf16" / "02-var1.json");
  ASSERT_EQ(a.positions.size(), b.positions.size());
  double worst = 0;
  for (std::size_t i = 0; i < a.positions.size(); ++i)
    worst = std::max(worst, static_cast<double>(std::abs(a.positions[i] - b.positions[i])));
  std::printf("  bf16 vs float32, 10 most-likely frames: largest joint difference %.2f mm\n", worst * 1000);
  EXPECT_GT(worst, 0.0);
  EXPECT_LT(worst, 0.05);  // metres
}

// A line of a child's stdout and when it arrived, in seconds from the start.
struct TimedLine {
  std::string text;
  double seconds;
};

// Runs `chor ARGS` and reads its stdout as it comes, noting when each line
// arrives (the stream flushes after every frame).
std::vector<TimedLine> read_chor_lines_as_they_come(const std::string& args, int& exit_code) {
  const auto start = std::chrono::steady_clock::now();
  FILE* pipe = popen((std::string(CHOR_BINARY) + " " + args).c_str(), "r");
  if (!pipe) {
    ADD_FAILURE() << "popen failed";
    exit_code = -1;
    return {};
  }
  std::vector<TimedLine> lines;
  char* buffer = nullptr;
  std::size_t capacity = 0;
  for (ssize_t n; (n = getline(&buffer, &capacity, pipe)) > 0;) {
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    lines.push_back({std::string(buffer, static_cast<std::size_t>(n) - (buffer[n - 1] == '\n')), seconds});
  }
  std::free(buffer);
  const int status = pclose(pipe);
  exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return lines;
}

// When each frame of a stream of `variations` arrived (its first line's time),
// checking every line's fields on the way.
std::vector<double> frame_arrivals(const std::vector<TimedLine>& lines, int variations) {
  std::vector<double> arrivals;
  if (lines.empty()) return arrivals;
  const auto header = nlohmann::json::parse(lines[0].text);
  EXPECT_EQ(header["format"], "chor.stream");
  EXPECT_EQ(header["variations"], variations);
  EXPECT_EQ(header["skeleton"]["joints"].size(), 25u);
  const double fps = header["fps"].get<double>();
  for (std::size_t i = 1; i < lines.size(); ++i) {
    const auto f = nlohmann::json::parse(lines[i].text);
    const int frame = static_cast<int>(i - 1) / variations;
    EXPECT_EQ(f["frame"], frame);
    EXPECT_EQ(f["variation"], static_cast<int>(i - 1) % variations + 1);
    EXPECT_NEAR(f["t"].get<double>(), frame / fps, 1e-4) << "the motion's own clock";
    EXPECT_EQ(f["positions"].size(), 25u);
    if (f["variation"] == 1) arrivals.push_back(lines[i].seconds);
  }
  return arrivals;
}

// The pacing itself: frame t is due t / rate after the first, so the frames'
// arrival times are measured, not the process's, whose model loading and
// priming come before the first frame and are not paced. A rate unlike the
// model's 30 fps, so that pacing by the model's rate would fail too.
TEST_F(GenerateTest, CliStreamsJsonLinesAtTheRate) {
  const int frames = 20, variations = 2, rate = 20;
  const std::string cmd = fmt::format("generate --model {} --prime {}:0-200 --fps-in 60 --stream -q --variations {} "
                                      "--frames {} --rate ",
                                      run.string(), salsa("02.bvh"), variations, frames);
  int exit_code = -1;
  const std::vector<TimedLine> paced = read_chor_lines_as_they_come(cmd + std::to_string(rate), exit_code);
  ASSERT_EQ(exit_code, 0);
  ASSERT_EQ(paced.size(), 1u + frames * variations);
  const std::vector<double> at = frame_arrivals(paced, variations);
  ASSERT_EQ(at.size(), static_cast<std::size_t>(frames));
  std::vector<double> intervals;
  for (std::size_t t = 1; t < at.size(); ++t) intervals.push_back(at[t] - at[t - 1]);
  std::sort(intervals.begin(), intervals.end());
  const double median = intervals[intervals.size() / 2], span = at.back() - at[1];
  std::printf("  --rate %d: frame intervals median %.1f ms (%.1f-%.1f), frame 1 to %d %.3f s; startup %.3f s\n", rate,
              1000 * median, 1000 * intervals.front(), 1000 * intervals.back(), frames - 1, span, at.front());
  // A late frame shortens the interval after it (the next is due on time), so
  // the median interval is the period even on a loaded machine.
  EXPECT_NEAR(median, 1.0 / rate, 0.2 / rate) << "frames come 1/rate apart";
  // No frame comes early: from frame 1 to the last, frames - 2 periods, less
  // frame 1's lateness (allowed: a period). From frame 1, as frame 0 may be
  // late by the first step's one-off costs.
  EXPECT_GE(span, (frames - 3.0) / rate);
  // Unpaced, the same frames come as fast as they are made.
  const std::vector<TimedLine> fast = read_chor_lines_as_they_come(cmd + "0", exit_code);
  ASSERT_EQ(exit_code, 0) << "as fast as possible";
  const std::vector<double> fast_at = frame_arrivals(fast, variations);
  ASSERT_EQ(fast_at.size(), static_cast<std::size_t>(frames));
  EXPECT_LT(fast_at.back() - fast_at[1], span / 2);
}

TEST_F(GenerateTest, CliRefusesBadInputWithClearErrors) {
  test::TempDir out;
  const std::string o = " -o " + (out.path / "g").string();
  const std::string model_flag = "generate --model " + run.string() + " --fps-in 60 --prime ";
  struct Case {
    std::string args;
    int exit_code;
    std::string message;
  };
  const fs::path broken = out.path / "broken";
  fs::create_directories(broken / "checkpoints" / "best");
  fs::copy_file(run / "config.json", broken / "config.json");
  test::TempDir files;
  files.file("model.safetensors", "not safetensors");
  fs::copy_file(files.path / "model.safetensors", broken / "checkpoints" / "best" / "model.safetensors");
  const fs::path stick = files.file("stick.bvh", "HIERARCHY\nROOT a\n{\n OFFSET 0 0 0\n CHANNELS 3 Xposition Yposition "
                                                 "Zposition\n End Site\n {\n OFFSET 0 1 0\n }\n}\nMOTION\nFrames: 3\n"
                                                 "Frame Time: 0.033333\n0 0 0\n1 0 0\n2 0 0\n");
  const std::vector<Case> cases = {
      {"generate --model /no/such/run --prime " + salsa("02.bvh") + o, 1, "not a chor run folder"},
      {"generate --model " + broken.string() + " --prime " + salsa("02.bvh") + o, 1, "model.safetensors"},
      {model_flag + salsa("02.bvh") + ":0-1" + o, 1, "generation needs at least 2"},
      {model_flag + salsa("02.bvh") + ":100-99999" + o, 2, "not within the file's 2102 frames"},
      {model_flag + salsa("02.bvh") + ":300-200" + o, 2, "START < END"},
      {model_flag + stick.string() + o, 1, "kinect25 skeleton"},
      {model_flag + "/no/such/prime.bvh" + o, 1, "/no/such/prime.bvh"},
      {model_flag + salsa("02.bvh") + " --frames 0" + o, 2, "--frames"},
      {model_flag + salsa("02.bvh") + " --temperature -1" + o, 2, "--temperature"},
      {model_flag + salsa("02.bvh") + " --format bvh,fbx" + o, 2, "'fbx' is not bvh, csv or npy"},
      {model_flag + salsa("02.bvh") + " --sigma-schedule 0:1,60" + o, 2, "'60' is not SECONDS:FACTOR"},
      {model_flag + salsa("02.bvh") + " --sigma-schedule 10:1,5:1" + o, 2, "key 2: 5 s does not come after 10 s"},
      {model_flag + salsa("02.bvh") + " --component-temperature 0" + o, 2, "--component-temperature"},
      {model_flag + salsa("02.bvh"), 2, "-o/--output"},
  };
  for (const Case& c : cases) {
    const auto r = run_chor(c.args);
    EXPECT_EQ(r.exit_code, c.exit_code) << c.args << "\n" << r.output;
    EXPECT_TRUE(contains(r.output, c.message)) << c.args << "\n" << r.output;
    EXPECT_FALSE(contains(r.output, "terminate")) << r.output;
  }
  EXPECT_FALSE(fs::exists(out.path / "g" / "generate.json")) << "nothing written for a refused generation";
}

}  // namespace
}  // namespace chor::generate
