// chor eval end to end: tiny MDN and MSE runs trained on two salsa takes,
// measured through the library and the CLI beside constant velocity and the
// real held-out dance; and its refusals.
#include <cmath>
#include <filesystem>
#include <iostream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/atomic_file.hpp"
#include "common/errors.hpp"
#include "eval/evaluate.hpp"
#include "motion/corpus.hpp"
#include "motion/import.hpp"
#include "train/trainer.hpp"
#include "test_util.hpp"
#include "tiny_run.hpp"

namespace chor::eval {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using test::run_chor;

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

std::string salsa(const std::string& file) { return test::shared_data("cmu-dance/salsa/" + file).string(); }

Corpus salsa_corpus(SkeletonMode skeleton, double val_fraction) {
  ImportOptions o;
  o.fps_in = {parse_fps_override("60")};
  o.skeleton = skeleton;
  std::vector<Clip> clips = {import_clip(salsa("01.bvh"), o), import_clip(salsa("02.bvh"), o)};
  return build_corpus(std::move(clips), {.val_fraction = val_fraction, .mode = "chunks", .seed = 1},
                      to_string(skeleton));
}

fs::path train_tiny_run(const Corpus& corpus, const fs::path& run, nn::HeadKind head) {
  nn::ModelConfig model = test::tiny_model();
  model.head = head;
  return test::train_tiny_model(corpus, run, model);
}

const Settings kSmall{.primes = 2, .prime_seconds = 2, .seconds = 20, .generation = {.variations = 2, .seed = 5}};

struct EvalTest : ::testing::Test {
  static void SetUpTestSuite() {
    tmp = new test::TempDir;
    const Corpus corpus = salsa_corpus(SkeletonMode::Kinect25, 0.2);
    save_corpus(corpus, tmp->path / "corpus", false);
    save_corpus(salsa_corpus(SkeletonMode::Native, 0.2), tmp->path / "native", false);
    save_corpus(salsa_corpus(SkeletonMode::Kinect25, 0), tmp->path / "unsplit", false);
    train_tiny_run(corpus, tmp->path / "mdn", nn::HeadKind::Mdn);
    train_tiny_run(corpus, tmp->path / "mse", nn::HeadKind::Mse);
    report = new Report(evaluate({tmp->path / "mdn", tmp->path / "corpus", tmp->path / "mse"}, kSmall));
  }
  static void TearDownTestSuite() {
    delete report;
    delete tmp;
  }
  static fs::path path(const char* name) { return tmp->path / name; }
  static const Method& method(const char* key) {
    const Method* m = report->find(key);
    if (!m) throw std::logic_error(std::string("no method ") + key);
    return *m;
  }
  static inline test::TempDir* tmp = nullptr;
  static inline Report* report = nullptr;
};

TEST_F(EvalTest, ReportsTheModelBesideItsBaselinesAndRealDance) {
  ASSERT_EQ(report->methods.size(), 4u);
  EXPECT_EQ(report->methods[0].key, "model");
  EXPECT_EQ(report->methods[1].key, "mse_baseline");
  EXPECT_EQ(report->methods[1].label, "MSE LSTM");
  EXPECT_EQ(report->methods[2].key, "constant_velocity");
  EXPECT_EQ(report->methods[3].key, "real");
  // Two primes of 2 s from the two validation clips, at the start of each.
  ASSERT_EQ(report->primes.size(), 2u);
  EXPECT_NE(report->primes[0].clip, report->primes[1].clip);
  EXPECT_EQ(report->primes[0].end - report->primes[0].begin, 60u);
  const Validation& v = *method("model").validation;
  EXPECT_TRUE(std::isfinite(v.nll_per_frame));
  EXPECT_NEAR(v.nll_per_dim, v.nll_per_frame / 75, 1e-12);
  EXPECT_GT(v.windows, 0u);
  EXPECT_TRUE(std::isnan(method("mse_baseline").validation->nll_per_frame)) << "no likelihood from a regression";
  EXPECT_TRUE(std::isfinite(method("mse_baseline").validation->mse));
  EXPECT_TRUE(std::isfinite(method("constant_velocity").validation->mse));
  EXPECT_FALSE(method("real").validation);
  for (const char* key : {"model", "mse_baseline", "constant_velocity"}) {
    EXPECT_EQ(method(key).motion.clips, 4u) << key;
    EXPECT_NEAR(method(key).motion.seconds, 2 * 2 * 20.0, 1e-9) << key;
    EXPECT_EQ(method(key).motion.energy.windows, 4u * 20) << key;
  }
  EXPECT_EQ(method("real").motion.clips, 2u);
  ASSERT_TRUE(report->reference.distribution);
  for (const char* key : {"model", "mse_baseline", "constant_velocity"}) {
    ASSERT_TRUE(method(key).motion.distribution) << key;
    EXPECT_EQ(method(key).motion.distribution->windows, 4u * 7) << key << ": 7 windows of 5 s every 2.5 s in 20 s";
  }
  EXPECT_EQ(report->reference.foot_joints,
            (std::vector<std::string>{"AnkleLeft", "FootLeft", "AnkleRight", "FootRight"}));
}

TEST_F(EvalTest, ConstantVelocityDriftsWhileRealDanceKeepsItsBones) {
  const BoneDeviation& cv = method("constant_velocity").motion.bones;
  const BoneDeviation& real = method("real").motion.bones;
  ASSERT_EQ(cv.over_time_m.size(), 2u) << "20 s in windows of 10 s";
  EXPECT_GT(cv.over_time_m[1], 1.5 * cv.over_time_m[0]) << "the bones stretch on as the joints fly apart";
  EXPECT_LT(real.mean_m, 0.01) << "retargeted real dance: bones within a cm";
  EXPECT_LT(real.p95_m, 0.03);
  EXPECT_GT(cv.mean_m, 10 * real.mean_m);
  std::cout << "  bone deviation: constant velocity " << cv.over_time_m[0] * 100 << " -> " << cv.over_time_m[1] * 100
            << " cm, real " << real.mean_m * 100 << " cm\n";
  // Retargeted real dance keeps its rigid distances to a few mm, but not to 0
  // (the Kinect joints are landmarks on a CMU body, SpineShoulder a midpoint).
  const DistanceDeviation& stretch = method("real").motion.stretch;
  EXPECT_GT(stretch.mean_m, 0.0);
  EXPECT_LT(stretch.mean_m, 0.01);
  EXPECT_GT(method("constant_velocity").motion.stretch.mean_m, 10 * stretch.mean_m);
  // Real held-out dance is not the training dance: FID above 0, and below constant velocity's.
  const auto& real_d = method("real").motion.distribution;
  const auto& cv_d = method("constant_velocity").motion.distribution;
  ASSERT_TRUE(real_d && cv_d);
  EXPECT_GT(real_d->fid_k, 0.0);
  EXPECT_GT(real_d->fid_g, 0.0);
  EXPECT_LT(real_d->fid_k, cv_d->fid_k);
  EXPECT_GT(real_d->div_k, 0.0);
  std::cout << "  real held-out: stretch " << stretch.mean_m * 100 << " cm, FID_k " << real_d->fid_k << ", FID_g "
            << real_d->fid_g << ", PFC " << real_d->pfc << "; constant velocity FID_k " << cv_d->fid_k << "\n";
  // Real dance moves, and is new against the training takes without being far from them.
  const Energy& e = method("real").motion.energy;
  EXPECT_GT(e.mean_mps, report->reference.freeze_below_mps * 5);
  EXPECT_LT(e.frozen_fraction, 0.5);
  ASSERT_TRUE(method("real").motion.novelty);
  EXPECT_GT(method("real").motion.novelty->mean_m, 0.0);
  EXPECT_LT(method("real").motion.novelty->mean_m, 0.5);
}

// --hold-bones: the model's frames stay on the prime's bone lengths, which
// are the dancer's, so its deviation from the training skeleton falls to
// real dance's level.
TEST_F(EvalTest, HeldBonesBringTheModelsBoneDeviationToRealDances) {
  Settings s = kSmall;
  s.seconds = 5;
  const Inputs in{path("mdn"), path("corpus"), std::nullopt};
  const Report free = evaluate(in, s);
  s.generation.hold_bones = true;
  const Report held = evaluate(in, s);
  const double free_cm = free.find("model")->motion.bones.mean_m * 100,
               held_cm = held.find("model")->motion.bones.mean_m * 100;
  EXPECT_LT(held_cm, 1.0);
  EXPECT_GT(free_cm, 5 * held_cm);
  EXPECT_TRUE(to_json(held)["settings"]["hold_bones"].get<bool>());
  std::cout << "  model bone deviation: " << free_cm << " cm free, " << held_cm << " cm held\n";
}

// A rotations model is validated in its own 112-wide frames, and its dance
// keeps its bones without --hold-bones (deviation from the corpus's lengths
// is then only the primes' bodies against the corpus's).
TEST_F(EvalTest, ARotationsModelIsValidatedInItsFramesAndKeepsItsBones) {
  const Corpus corpus = load_corpus(path("corpus"));
  test::train_tiny_model(corpus, path("rotations"), test::tiny_model(), Coordinates::Rotations);
  Settings s = kSmall;
  s.seconds = 3;
  const Report r = evaluate({path("rotations"), path("corpus"), std::nullopt}, s);
  const Validation& v = *r.find("model")->validation;
  EXPECT_TRUE(std::isfinite(v.nll_per_frame));
  EXPECT_NEAR(v.nll_per_dim, v.nll_per_frame / 112, 1e-12);
  EXPECT_LT(r.find("model")->motion.bones.mean_m * 100, 1.0) << "cm, free";
}

TEST_F(EvalTest, OnlyTheSampledModelsVariationsDiffer) {
  ASSERT_TRUE(method("model").motion.diversity);
  EXPECT_GT(method("model").motion.diversity->mean_m, 0.0);
  EXPECT_DOUBLE_EQ(method("mse_baseline").motion.diversity->mean_m, 0.0) << "a regression is deterministic";
  EXPECT_DOUBLE_EQ(method("constant_velocity").motion.diversity->mean_m, 0.0);
  EXPECT_EQ(method("model").motion.diversity->pairs, 2u) << "one pair per prime";
  EXPECT_EQ(method("real").motion.diversity->pairs, 1u) << "the two held-out clips";
}

TEST_F(EvalTest, TheSameSeedGivesTheSameReport) {
  Settings s = kSmall;
  s.seconds = 5;
  const Inputs in{path("mdn"), path("corpus"), std::nullopt};
  const json a = to_json(evaluate(in, s)), b = to_json(evaluate(in, s));
  EXPECT_EQ(a.dump(), b.dump());
  s.generation.seed = 6;
  const json c = to_json(evaluate(in, s));
  EXPECT_NE(a["methods"]["model"]["jerk_mps3"], c["methods"]["model"]["jerk_mps3"]);
  EXPECT_EQ(a["methods"]["real"].dump(), c["methods"]["real"].dump());
  EXPECT_FALSE(a["methods"].contains("mse_baseline"));
  EXPECT_TRUE(contains(a["notes"].dump(), "no --baseline given")) << a["notes"];
}

// Rigid stretch works on any skeleton; the SMPL measures need Kinect joints,
// and a skeleton without them gets a note instead.
TEST_F(EvalTest, ASkeletonWithoutKinectJointsLeavesTheDistributionOutWithANote) {
  const Corpus native = load_corpus(path("native"));
  nn::ModelConfig model = test::tiny_model();
  model.input = static_cast<int>(native.skeleton.size() * 3);
  train::TrainConfig c;
  c.model = model;
  c.seq = 16;
  c.batch = 2;
  c.steps = 2;  // a run folder to load, not dance
  c.val_every = 2;
  c.val_windows = 2;
  train::train(native, "native", c, path("native-run"), false, [](const train::StepReport&) {});
  const Report r = evaluate({path("native-run"), path("native"), std::nullopt},
                            {.primes = 1, .prime_seconds = 2, .seconds = 6, .generation = {.variations = 1}});
  EXPECT_FALSE(r.reference.distribution);
  for (const Method& m : r.methods) EXPECT_FALSE(m.motion.distribution) << m.key;
  const std::string notes = json(r.notes).dump();
  EXPECT_TRUE(contains(notes, "FID_k, FID_g, Div_k, Div_g and PFC are left out")) << notes;
  EXPECT_TRUE(contains(notes, "skeleton: has no SpineBase")) << notes;
  EXPECT_GT(r.reference.rigid.size(), native.skeleton.bones().size() / 2);
  EXPECT_TRUE(std::isfinite(r.find("real")->motion.stretch.mean_m));
  const json j = to_json(r);
  EXPECT_TRUE(j["reference"]["distribution"].is_null());
  EXPECT_TRUE(j["methods"]["model"]["distribution"].is_null());
}

TEST_F(EvalTest, RefusesRunsAndCorporaThatDoNotFit) {
  try {
    evaluate({path("mdn"), path("native"), std::nullopt}, kSmall);
    ADD_FAILURE() << "a native-skeleton corpus for a kinect25 model";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "skeleton");
    EXPECT_EQ(e.file(), (path("native") / "corpus.json").string());
  }
  try {
    evaluate({path("mdn"), path("unsplit"), std::nullopt}, kSmall);
    ADD_FAILURE() << "a corpus without validation clips";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "clips");
    EXPECT_TRUE(contains(e.what(), "no validation clips")) << e.what();
  }
  EXPECT_THROW(evaluate({path("nothing"), path("corpus"), std::nullopt}, kSmall), InputError);
  EXPECT_THROW(evaluate({path("mdn"), path("corpus"), path("nothing")}, kSmall), InputError);
  for (Settings bad : {Settings{.primes = 0}, Settings{.seconds = -1}, Settings{.generation = {.variations = 0}},
                       Settings{.prime_seconds = 0}, Settings{.checkpoint = "newest"}})
    EXPECT_THROW(evaluate({path("mdn"), path("corpus"), std::nullopt}, bad), ParameterError);
  EXPECT_THROW(evaluate({path("mdn"), path("corpus"), std::nullopt}, {.primes = 500, .prime_seconds = 2}),
               ParameterError)
      << "more primes than the validation clips hold";
}

TEST_F(EvalTest, MeasuresEveryMinuteAndHoldsTheModelToTheTargets) {
  for (const char* key : {"model", "mse_baseline", "constant_velocity"}) {
    const auto& minutes = method(key).motion.minutes;
    ASSERT_EQ(minutes.size(), 1u) << key << ": 20 s is one, partial, minute";
    EXPECT_NEAR(minutes[0].seconds, 4 * 20.0, 1e-9) << key;
    EXPECT_EQ(minutes[0].clips, 4u) << key;
    EXPECT_EQ(minutes[0].windows, 4u * 7) << key;
    // The one minute holds all the frames: its figures are the whole's.
    const QualityFigures all = quality_summary(method(key).motion), first = minutes[0].figures;
    EXPECT_NEAR(first.speed_mps, all.speed_mps, 1e-9 * all.speed_mps) << key;
    EXPECT_NEAR(first.stretch_cm, all.stretch_cm, 1e-9 * all.stretch_cm) << key;
    EXPECT_NEAR(first.jerk_mps3, all.jerk_mps3, 1e-9 * (1 + all.jerk_mps3)) << key;
    EXPECT_NEAR(first.fid_k, all.fid_k, 1e-6 * all.fid_k) << key;
    EXPECT_EQ(first.novelty_m, all.novelty_m) << key;
  }
  EXPECT_TRUE(method("real").motion.minutes.empty()) << "real held-out dance is one figure";
  ASSERT_EQ(report->targets.size(), 10u);
  for (const TargetCheck& t : report->targets) {
    EXPECT_EQ(t.minutes, 1u) << t.label;
    EXPECT_EQ(t.measured, t.against != "paper") << t.label << ": the MSE baseline ran, the paper's setup did not";
  }
  const TargetCheck& speed = report->targets[1];
  EXPECT_EQ(speed.measure, "speed_mps");
  EXPECT_DOUBLE_EQ(speed.reference, method("real").motion.energy.mean_mps);
  EXPECT_EQ(speed.met, speed.bound.holds(speed.value) && speed.minutes_met == 1);
}

TEST_F(EvalTest, ThePapersSetupIsSampledUnbiasedBesideTheModel) {
  Settings s{.primes = 1, .prime_seconds = 2, .seconds = 8, .generation = {.variations = 1, .seed = 3}};
  s.generation.rigid = true;
  s.generation.sampling.temperature = 0.5;
  Inputs in{path("mdn"), path("corpus"), std::nullopt, path("mdn")};
  const Report r = evaluate(in, s);
  const Method* paper = r.find("paper");
  ASSERT_TRUE(paper);
  EXPECT_EQ(paper->label, "paper's setup");
  // The same weights, sampled as the paper samples: it is not the model's dance.
  EXPECT_NE(paper->motion.jerk_mps3, r.methods.front().motion.jerk_mps3);
  EXPECT_LT(r.methods.front().motion.bones.mean_m, 0.1 * paper->motion.bones.mean_m)
      << "the model generates --rigid, on the prime's bones; the paper's setup does not";
  ASSERT_EQ(paper->motion.minutes.size(), 1u);
  std::size_t against_paper = 0;
  for (const TargetCheck& t : r.targets) {
    if (t.against != "paper") continue;
    ++against_paper;
    EXPECT_TRUE(t.measured) << t.label;
  }
  EXPECT_EQ(against_paper, 2u) << "FID_k and FID_g against the paper's setup";
  const json j = to_json(r);
  EXPECT_TRUE(j["methods"]["paper"]["over_minutes"].is_array());
}

// ---------------------------------------------------------------- chor eval

TEST_F(EvalTest, CliPrintsTheTableAndWritesTheJson) {
  test::TempDir out;
  const fs::path file = out.path / "sub" / "eval.json";
  const auto r = run_chor("eval --model " + path("mdn").string() + " --corpus " + path("corpus").string() +
                          " --baseline " + path("mse").string() +
                          " --primes 2 --prime-seconds 2 --seconds 20 --variations 2 --seed 5 -q -o " + file.string() +
                          // the paper's sampling, as the library's report below
                          " --no-rigid --no-plant-feet --noise-frames 0 --sigma-schedule ''");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::cout << r.output;
  for (const char* part :
       {"NLL/frame", "MDN model", "MSE LSTM", "constant velocity", "real held-out", "bone deviation, mean (cm)",
        "10-20 s", "frozen 1-s windows", "foot skating", "diversity across variations", "novelty",
        "rigid stretch, mean", "FID_k", "FID_g", "Div_k", "Div_g", "PFC", "two halves of the training clips", "wrote "})
    EXPECT_TRUE(contains(r.output, part)) << part << "\n" << r.output;
  const json j = json::parse(read_file(file));
  EXPECT_EQ(j["format"], "chor.eval");
  EXPECT_EQ(j["settings"]["primes"], 2);
  EXPECT_EQ(j["primes"].size(), 2u);
  EXPECT_EQ(j["reference"]["bone_lengths_m"].size(), 24u);
  EXPECT_TRUE(j["reference"]["bone_lengths_m"]["KneeLeft-AnkleLeft"].is_number());
  EXPECT_TRUE(j["reference"]["rigid_pairs_m"]["HipLeft-HipRight"].is_number()) << j["reference"]["rigid_pairs_m"];
  EXPECT_TRUE(j["reference"]["rigid_pairs_m"]["ShoulderLeft-ShoulderRight"].is_number());
  EXPECT_FALSE(j["reference"]["rigid_pairs_m"].contains("ShoulderLeft-WristLeft")) << "across a bending elbow";
  EXPECT_GT(j["reference"]["rigid_pairs_m"].size(), 24u) << "more than the bones";
  const json& dist = j["reference"]["distribution"];
  EXPECT_GT(dist["training_windows"].get<int>(), 2);
  EXPECT_TRUE(dist["halves"]["fid_k"].is_number());
  EXPECT_EQ(dist["smpl_from"]["left_collar"], json({"SpineShoulder", "ShoulderLeft"}));
  for (const char* key : {"model", "mse_baseline", "constant_velocity", "real"}) {
    const json& m = j["methods"][key];
    ASSERT_TRUE(m.is_object()) << key;
    for (const char* field : {"bone_deviation", "energy", "jerk_mps3", "foot_skating", "diversity", "novelty"})
      EXPECT_TRUE(m.contains(field)) << key << "." << field;
    for (const char* field : {"mean_cm", "mean_percent", "p95_cm", "over_time_cm"})
      EXPECT_TRUE(m["rigid_stretch"].contains(field)) << key << ".rigid_stretch." << field;
    for (const char* field : {"fid_k", "fid_g", "div_k", "div_g", "pfc"})
      EXPECT_TRUE(m["distribution"][field].is_number()) << key << ".distribution." << field;
    EXPECT_EQ(m["bone_deviation"]["over_time_cm"].size(), std::string(key) == "real" ? 1u : 2u)
        << key << ": 20 s in windows of 10 s (the held-out clips are shorter)";
    // Issue 30: grounding, and the classifier test against the real held-out windows (real: training against them).
    for (const char* field : {"on_floor_fraction", "root_height_m", "knee_angle_deg"})
      EXPECT_TRUE(m["grounding"][field].is_number()) << key << ".grounding." << field;
    ASSERT_TRUE(m["classifier"].is_object()) << key;
    EXPECT_GE(m["classifier"]["accuracy"].get<double>(), 0.0) << key;
    EXPECT_LE(m["classifier"]["accuracy"].get<double>(), 1.0) << key;
    for (const char* g : {"pose", "speed", "acceleration", "jerk", "root_path"})
      EXPECT_TRUE(m["classifier"]["groups"][g].is_number()) << key << ".classifier.groups." << g;
    EXPECT_EQ(m["classifier"]["windows"], std::min(m["classifier"]["windows_a"], m["classifier"]["windows_b"])) << key;
  }
  EXPECT_GT(j["methods"]["constant_velocity"]["classifier"]["accuracy"].get<double>(), 0.9) << "told at once";
  EXPECT_EQ(j["reference"]["classifier"]["folds"], 5);
  for (const char* part : {"realism (MDN model", "classifier accuracy, all features", "foot on its floor",
                           "root above its floor", "knee angle"})
    EXPECT_TRUE(contains(r.output, part)) << part;
  EXPECT_TRUE(j["methods"]["model"]["validation"]["nll_per_frame"].is_number());
  EXPECT_TRUE(j["methods"]["constant_velocity"]["validation"]["nll_per_frame"].is_null());
  EXPECT_TRUE(j["methods"]["real"]["validation"].is_null());
  EXPECT_EQ(j["methods"]["model"]["energy"]["over_time_mps"].size(), 20u);
  // The quality benchmark: each generated method minute by minute, the model's targets against real dance.
  ASSERT_EQ(j["methods"]["model"]["over_minutes"].size(), 1u);
  for (const char* field : {"minute", "stretch_cm", "speed_mps", "frozen_fraction", "jerk_mps3", "skating_fraction",
                            "novelty_m", "fid_k", "fid_g"})
    EXPECT_TRUE(j["methods"]["model"]["over_minutes"][0][field].is_number()) << field;
  EXPECT_TRUE(j["methods"]["real"]["over_minutes"].is_null());
  ASSERT_EQ(j["targets"]["checks"].size(), 10u);
  EXPECT_EQ(j["targets"]["checks"][0]["measure"], "stretch_cm");
  EXPECT_TRUE(j["targets"]["checks"][0]["met"].is_boolean());
  EXPECT_TRUE(contains(r.output, "targets (MDN model")) << r.output;
  EXPECT_TRUE(contains(r.output, "MDN model per minute")) << r.output;
  // The library's report, to the bit: the CLI only prints and writes it.
  EXPECT_EQ(j["methods"].dump(), to_json(*report)["methods"].dump());
}

TEST_F(EvalTest, CliRefusesBadInputWithClearErrors) {
  test::TempDir out;
  const fs::path file = out.path / "eval.json";
  test::TempDir files;
  fs::create_directories(files.path / "corpus");
  files.file("corpus/corpus.json", "{not json");
  const fs::path broken = files.path / "broken-run";  // a run whose weights are not safetensors
  fs::create_directories(broken / "checkpoints" / "best");
  fs::copy_file(path("mdn") / "config.json", broken / "config.json");
  files.file("broken-run/checkpoints/best/model.safetensors", "not safetensors");
  const std::string model = " --model " + path("mdn").string(), corpus = " --corpus " + path("corpus").string();
  struct Case {
    std::string args;
    int exit_code;
    std::string message;
  };
  const std::vector<Case> cases = {
      {"eval --model /no/such/run" + corpus, 1, "not a chor run folder"},
      {"eval --model " + broken.string() + corpus, 1, "model.safetensors"},
      {"eval" + model + " --corpus /no/such/corpus", 1, "/no/such/corpus: no such corpus folder"},
      {"eval" + model + " --corpus " + (files.path / "corpus").string(), 1, "corpus.json"},
      {"eval" + model + " --corpus " + path("native").string(), 1, "skeleton: the corpus's"},
      {"eval" + model + " --corpus " + path("unsplit").string(), 1, "no validation clips"},
      {"eval" + model + corpus + " --baseline /no/such/baseline", 1, "/no/such/baseline"},
      {"eval" + model + corpus + " --primes 0", 2, "--primes"},
      {"eval" + model + corpus + " --seconds -1", 2, "--seconds"},
      {"eval" + model + corpus + " --variations 0", 2, "--variations"},
      {"eval" + model + corpus + " --primes 500 --prime-seconds 2", 2, "hold only"},
  };
  for (const Case& c : cases) {
    const auto r = run_chor(c.args + " -q -o " + file.string());
    EXPECT_EQ(r.exit_code, c.exit_code) << c.args << "\n" << r.output;
    EXPECT_TRUE(contains(r.output, c.message)) << c.args << "\n" << r.output;
    EXPECT_FALSE(contains(r.output, "terminate")) << r.output;
  }
  EXPECT_FALSE(fs::exists(file)) << "nothing written for a refused evaluation";
}

}  // namespace
}  // namespace chor::eval
