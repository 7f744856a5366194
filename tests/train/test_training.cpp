#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include <gtest/gtest.h>

#include "nn/lstm_kernels.hpp"

#include "common/errors.hpp"
#include "common/safetensors.hpp"
#include "motion/corpus.hpp"
#include "motion/import.hpp"
#include "train/optimizer.hpp"
#include "model/run_folder.hpp"
#include "train/run_folder.hpp"
#include "train/trainer.hpp"
#include "train/training_input.hpp"
#include "train/windows.hpp"
#include "test_util.hpp"

namespace chor::train {
namespace {

namespace fs = std::filesystem;

// A corpus of real dance: four salsa takes and two Indian solos, on Kinect25 at 30 fps.
const Corpus& dance_corpus() {
  static const Corpus corpus = [] {
    ImportOptions o;
    o.fps_in = {parse_fps_override("salsa=60")};
    std::vector<Clip> clips;
    for (const char* f : {"salsa/01.bvh", "salsa/02.bvh", "salsa/03.bvh", "salsa/04.bvh", "indian/04.bvh",
                          "indian/06.bvh"})
      clips.push_back(import_clip(test::shared_data(std::string("cmu-dance/") + f), o));
    return build_corpus(std::move(clips), {.val_fraction = 0.2, .mode = "chunks", .seed = 1}, "kinect25");
  }();
  return corpus;
}

TrainConfig small_config(long steps) {
  TrainConfig c;
  c.model = {.input = 75, .hidden = 16, .layers = 2, .mixtures = 3};
  c.seq = 16;
  c.batch = 4;
  c.steps = steps;
  c.val_every = 20;
  c.checkpoint_every = 1000;
  c.log_every = 10;
  c.val_windows = 8;
  return c;
}

// A model big enough to learn visibly in 200 steps.
TrainConfig learning_config() {
  TrainConfig c = small_config(200);
  c.model = {.input = 75, .hidden = 64, .layers = 2, .mixtures = 8};
  c.seq = 32;
  c.batch = 16;
  c.val_every = 200;
  return c;
}

// Validation NLL of the untrained model `c` would start from.
double initial_validation_nll(const TrainConfig& c, const Corpus& corpus) {
  std::vector<float> init;
  const nn::ModelLayout layout = nn::make_layout(c.model);
  nn::init_parameters(layout, c.seed, init);
  return validation_nll(layout, init, corpus, c.seq, c.val_windows, c.batch);
}

// Trains `c` into `run` and returns the last validation NLL it reported.
double train_to_last_validation(const TrainConfig& c, const Corpus& corpus, const fs::path& run) {
  double last_val = 0;
  train(corpus, "corpus", c, run, false, [&](const StepReport& r) {
    if (r.val_nll) last_val = *r.val_nll;
  });
  return last_val;
}

std::vector<float> weights_of(const fs::path& run) { return model::load_model(run, "latest").params; }

TEST(Training, ResumingGivesTheSameWeightsAsOneRun) {
  struct Case {
    OptimizerKind kind;
    bool tbptt;
    double noise;
  };
  for (const auto& [kind, tbptt, noise] : {Case{OptimizerKind::RMSProp, false, 0}, Case{OptimizerKind::Adam, false, 0},
                                           Case{OptimizerKind::RMSProp, true, 0}, Case{OptimizerKind::RMSProp, false, 0.1},
                                           Case{OptimizerKind::Adam, false, -1}}) {
    test::TempDir tmp;
    TrainConfig c = small_config(100);
    c.optimizer.kind = kind;
    c.tbptt = tbptt;
    c.input_noise = std::max(noise, 0.0);
    c.auto_condition = noise < 0 ? 4 : 0;  // the last case: auto-conditioning
    train(dance_corpus(), "corpus", c, tmp.path / "once", false, [](const StepReport&) {});
    c.steps = 50;
    train(dance_corpus(), "corpus", c, tmp.path / "twice", false, [](const StepReport&) {});
    c.steps = 100;
    long first_resumed = 0;
    train(dance_corpus(), "corpus", c, tmp.path / "twice", true, [&](const StepReport& r) {
      if (!first_resumed) first_resumed = r.step;
    });
    EXPECT_EQ(first_resumed, 51);
    const auto once = weights_of(tmp.path / "once"), twice = weights_of(tmp.path / "twice");
    ASSERT_EQ(once.size(), twice.size());
    EXPECT_TRUE(once == twice) << to_string(kind) << (tbptt ? " with truncated BPTT" : "")
                               << (noise > 0 ? " with input noise" : "") << (noise < 0 ? " auto-conditioned" : "")
                               << ": 50 + resume + 50 steps differ from 100 steps";
    // The weights did move: the comparison is not of two untouched initializations.
    std::vector<float> init;
    nn::init_parameters(nn::make_layout(c.model), c.seed, init);
    EXPECT_FALSE(init == once);
    // The log continues without a gap or a repeated step.
    std::ifstream log(tmp.path / "twice" / "log.jsonl");
    std::string line;
    long last = 0;
    while (std::getline(log, line)) {
      const long step = nlohmann::json::parse(line)["step"];
      EXPECT_GT(step, last);
      last = step;
    }
    EXPECT_EQ(last, 100);
  }
}

// A bfloat16 run resumes exactly too (the trainer keeps no bf16 state between
// steps: each pass packs its weights from the float32 master copy).
TEST(Training, ABfloat16RunResumesExactly) {
  if (!nn::bf16_training_available(small_config(100).model)) GTEST_SKIP() << "this CPU has no AVX512_BF16";
  test::TempDir tmp;
  TrainConfig c = small_config(60);
  c.bf16 = true;
  train(dance_corpus(), "corpus", c, tmp.path / "once", false, [](const StepReport&) {});
  c.steps = 30;
  train(dance_corpus(), "corpus", c, tmp.path / "twice", false, [](const StepReport&) {});
  c.steps = 60;  // (chor train --resume reads the run's config.json: "bf16": true)
  train(dance_corpus(), "corpus", c, tmp.path / "twice", true, [](const StepReport&) {});
  EXPECT_TRUE(weights_of(tmp.path / "once") == weights_of(tmp.path / "twice"));
}

// --bf16 where it cannot run: a clear error naming the flag, before any run folder is written.
TEST(Training, Bf16IsRefusedClearly) {
  test::TempDir tmp;
  TrainConfig c = small_config(10);
  c.bf16 = true;
  c.model.hidden = 40;
  try {
    train(dance_corpus(), "corpus", c, tmp.path / "run", false, [](const StepReport&) {});
    ADD_FAILURE() << "--bf16 with --hidden 40 trained";
  } catch (const ParameterError& e) {
    EXPECT_NE(std::string(e.what()).find("--bf16: the bfloat16 kernels need --hidden a multiple of 16"), std::string::npos) << e.what();
  }
  c.model.hidden = 64;
  nn::kernels::set_enabled(false);  // as on a CPU without AVX-512 (and so without AVX512_BF16)
  try {
    train(dance_corpus(), "corpus", c, tmp.path / "run", false, [](const StepReport&) {});
    ADD_FAILURE() << "--bf16 trained without the kernels";
  } catch (const ParameterError& e) {
    EXPECT_NE(std::string(e.what()).find("--bf16: this CPU has no AVX512_BF16"), std::string::npos) << e.what();
  }
  nn::kernels::set_enabled(true);
  EXPECT_FALSE(fs::exists(tmp.path / "run" / "config.json"));
}

// The validation NLLs a run logged, by step: every validation is logged.
std::vector<std::pair<long, double>> logged_validations(const fs::path& run) {
  std::vector<std::pair<long, double>> vals;
  std::ifstream log(run / "log.jsonl");
  std::string line;
  while (std::getline(log, line)) {
    const nlohmann::json j = nlohmann::json::parse(line);
    if (j.contains("val_nll")) vals.emplace_back(j["step"].get<long>(), j["val_nll"].get<double>());
  }
  return vals;
}

// A small delta-target MDN trained 300 steps on real dance, validated every 25
// steps (the NLL does not fall at every one: it rises at 100, 150 and 275);
// trained once per process (each test of it under ctest trains its own).
struct LearnedRun {
  test::TempDir tmp;
  fs::path run = tmp.path / "run";
  TrainConfig config = small_config(300);
  double last_val = 0;
  LearnedRun() {
    config.model = {.input = 75, .hidden = 64, .layers = 2, .mixtures = 8, .delta = true};
    config.seq = 32;
    config.batch = 16;
    config.val_every = 25;
    config.val_windows = 32;
    last_val = train_to_last_validation(config, dance_corpus(), run);
  }
};
const LearnedRun& small_learned_run() {
  static const LearnedRun learned;
  return learned;
}

TEST(Training, ASmallModelLearnsRealDance) {
  const Corpus& corpus = dance_corpus();
  const LearnedRun& learned = small_learned_run();
  const TrainConfig& c = learned.config;
  const double initial = initial_validation_nll(c, corpus);
  const double baseline = previous_frame_gaussian_nll(corpus, c.seq, c.val_windows);
  const double last_val = learned.last_val;
  std::printf("  validation NLL per frame: initial %.1f, after 300 steps %.1f; previous-frame Gaussian %.1f\n",
              initial, last_val, baseline);
  EXPECT_LT(last_val, initial - 100) << "well below its initial value";
  EXPECT_LT(last_val, baseline - 10) << "better than a Gaussian centred on the previous frame";
  // The best checkpoint holds the lowest of every validation NLL the run logged
  // (steps 25, 50, ..., 300), whichever step reached it.
  const auto vals = logged_validations(learned.run);
  ASSERT_EQ(vals.size(), 12u);
  EXPECT_EQ(vals.back().second, last_val);
  const auto lowest = *std::min_element(vals.begin(), vals.end(),
                                        [](const auto& a, const auto& b) { return a.second < b.second; });
  std::printf("  validation NLL every 25 steps:");
  for (const auto& [step, nll] : vals) std::printf(" %.1f", nll);
  std::printf("; the lowest at step %ld\n", lowest.first);
  const nlohmann::json best_state =
      nlohmann::json::parse(std::ifstream(learned.run / "checkpoints" / "best" / "state.json"));
  EXPECT_EQ(best_state["val_nll"].get<double>(), lowest.second);
  EXPECT_EQ(best_state["step"].get<long>(), lowest.first);
  const model::LoadedModel best = model::load_model(learned.run, "best");
  EXPECT_EQ(best.step, lowest.first);
  EXPECT_NEAR(validation_nll(best.layout, best.params, corpus, c.seq, c.val_windows, c.batch), lowest.second, 1e-3)
      << "the best checkpoint's weights give the lowest NLL again";
}

// The bfloat16 option is kept only while it stays within 1 % of float32 on a
// learned model. (Named *Learn*: CI's sanitized run leaves the learning tests out.)
TEST(Training, Bfloat16ProductsKeepALearnedModelWithinOnePercentOfFloat32) {
  if (!nn::kernels::bf16_available()) GTEST_SKIP() << "this CPU has no AVX512_BF16: the bfloat16 path cannot run";
  const Corpus& corpus = dance_corpus();
  const LearnedRun& learned = small_learned_run();
  const TrainConfig& c = learned.config;
  const model::LoadedModel best = model::load_model(learned.run, "best");
  const double f32 = validation_nll(best.layout, best.params, corpus, c.seq, c.val_windows, c.batch);
  const double bf16 = validation_nll(best.layout, best.params, corpus, c.seq, c.val_windows, c.batch, true);
  std::printf("  validation NLL in bfloat16 products %.2f, float32 %.2f (%.2f %%)\n", bf16, f32,
              100 * std::abs(bf16 - f32) / std::abs(f32));
  EXPECT_LT(std::abs(bf16 - f32), 0.01 * std::abs(f32));
  EXPECT_NE(bf16, f32) << "the bf16 path ran";
}

// Mixed-precision training (issue 35): the same run with every big product in
// bfloat16 learns as the float32 run does: its last validation NLL within 1 %
// of float32's (each along the way within 3 %: the two runs' rounding differs
// from the first step, and a small model's path wanders), and config.json says so.
TEST(Training, Bfloat16TrainingLearnsAsFloat32Does) {
  if (!nn::bf16_training_available(small_learned_run().config.model))
    GTEST_SKIP() << "this CPU has no AVX512_BF16: chor train --bf16 refuses to run (Training.Bf16IsRefusedClearly)";
  const LearnedRun& f32 = small_learned_run();
  test::TempDir tmp;
  TrainConfig c = f32.config;
  c.bf16 = true;
  const double last_val = train_to_last_validation(c, dance_corpus(), tmp.path / "run");
  const auto b16 = logged_validations(tmp.path / "run"), f = logged_validations(f32.run);
  ASSERT_EQ(b16.size(), f.size());
  double worst = 0;
  std::printf("  validation NLL every 25 steps, bf16 (float32):");
  for (std::size_t i = 0; i < f.size(); ++i) {
    std::printf(" %.1f (%.1f)", b16[i].second, f[i].second);
    worst = std::max(worst, std::abs(b16[i].second - f[i].second) / std::abs(f[i].second));
  }
  std::printf("; at most %.2f %% apart\n", 100 * worst);
  EXPECT_NE(last_val, f32.last_val) << "the bf16 run rounded";
  EXPECT_LT(std::abs(last_val - f32.last_val), 0.01 * std::abs(f32.last_val));
  EXPECT_LT(worst, 0.03);
  const nlohmann::json config = nlohmann::json::parse(std::ifstream(tmp.path / "run" / "config.json"));
  EXPECT_EQ(config["train"].value("bf16", false), true);
}

TEST(Training, ThePapersAbsoluteTargetLearnsToo) {
  test::TempDir tmp;
  const Corpus& corpus = dance_corpus();
  TrainConfig c = learning_config();
  const double initial = initial_validation_nll(c, corpus);
  const double last_val = train_to_last_validation(c, corpus, tmp.path / "run");
  std::printf("  absolute target: validation NLL per frame initial %.1f, after 200 steps %.1f\n", initial, last_val);
  EXPECT_LT(last_val, 0.6 * initial);
}

// Root-relative frames: the network reads and is validated on the corpus in
// those coordinates, with their own normalization (recorded in config.json).
TEST(Training, RootRelativeCoordinatesLearnOnTheirOwnNormalization) {
  test::TempDir tmp;
  const Corpus& corpus = dance_corpus();
  TrainConfig c = learning_config();
  c.coords = Coordinates::RootRelative;
  const Corpus relative = in_coordinates(corpus, c.coords);
  EXPECT_NEAR(relative.clips[0].clip.positions[3 * 3 + 1],
              corpus.clips[0].clip.positions[3 * 3 + 1] - corpus.clips[0].clip.positions[1], 1e-6)
      << "the head's height above the root";
  const double initial = initial_validation_nll(c, relative);
  const double last_val = train_to_last_validation(c, corpus, tmp.path / "run");
  std::printf("  root-relative: validation NLL per frame initial %.1f, after 200 steps %.1f, previous frame %.1f\n",
              initial, last_val, previous_frame_gaussian_nll(relative, c.seq, c.val_windows));
  EXPECT_LT(last_val, 0.7 * initial) << "it learns (an absolute target learns slowly: 102 to 63 in 200 steps)";
  const model::LoadedModel m = model::load_model(tmp.path / "run");
  EXPECT_EQ(m.config["train"]["coordinates"], "root-relative");
  EXPECT_EQ(m.config["normalization"]["std"].get<std::vector<float>>(), relative.normalization.std);
  EXPECT_NE(relative.normalization.std, corpus.normalization.std);
  EXPECT_NEAR(validation_nll(m.layout, m.params, relative, c.seq, c.val_windows, c.batch), last_val, 1e-3);
  // A world run cannot start from root-relative weights.
  TrainConfig world = small_config(1);
  world.model = c.model;
  world.init = (tmp.path / "run").string();
  try {
    train(corpus, "corpus", world, tmp.path / "world", false, [](const StepReport&) {});
    FAIL() << "a world run started from root-relative weights";
  } catch (const ParameterError& e) {
    EXPECT_NE(std::string(e.what()).find("coordinates"), std::string::npos) << e.what();
  }
}

TEST(Training, BaselinesAreMeasuredOnTheSameWindows) {
  test::TempDir tmp;
  const Corpus& corpus = dance_corpus();
  TrainConfig c = small_config(60);
  c.model.head = nn::HeadKind::Mse;
  const RunMetrics mse = train(corpus, "corpus", c, tmp.path / "mse", false, [](const StepReport&) {});
  EXPECT_TRUE(std::isnan(mse.model.nll)) << "a regression model has no likelihood";
  EXPECT_GT(mse.model.mse, 0);
  EXPECT_TRUE(std::isfinite(mse.model.mse));
  // Constant velocity has a low one-step error on dance at 30 fps (the paper's
  // point: yet it generates nothing). A property of the data, not of training.
  EXPECT_GT(mse.constant_velocity_mse, 0);
  EXPECT_LT(mse.constant_velocity_mse, 0.05);
  c.model.head = nn::HeadKind::Mdn;
  const RunMetrics mdn = train(corpus, "corpus", c, tmp.path / "mdn", false, [](const StepReport&) {});
  EXPECT_TRUE(std::isfinite(mdn.model.nll));
  EXPECT_TRUE(std::isfinite(mdn.model.mse));
  EXPECT_GT(mdn.model.windows, 0u);
  EXPECT_EQ(mdn.model.windows, mse.model.windows);
  EXPECT_DOUBLE_EQ(mdn.constant_velocity_mse, mse.constant_velocity_mse) << "the same validation windows";
  std::printf("  validation MSE per value: regression LSTM %.4f, MDN LSTM %.4f, constant velocity %.4f (%zu windows)\n",
              mse.model.mse, mdn.model.mse, mdn.constant_velocity_mse, mdn.model.windows);
  // Which of them is lower depends on how long the LSTMs trained, so no order
  // is asserted; what is, is that each measure is the one the library's
  // validation functions give on the validation windows, for the baselines and
  // for the final weights (the latest checkpoint) alike.
  EXPECT_DOUBLE_EQ(constant_velocity_mse(corpus, c.seq, c.val_windows), mdn.constant_velocity_mse);
  EXPECT_DOUBLE_EQ(previous_frame_gaussian_nll(corpus, c.seq, c.val_windows), mdn.previous_frame_nll);
  for (const auto& [name, metrics] : {std::pair{"mse", mse}, std::pair{"mdn", mdn}}) {
    const model::LoadedModel final_weights = model::load_model(tmp.path / name, "latest");
    const ValidationMetrics again =
        validation_metrics(final_weights.layout, final_weights.params, corpus, c.seq, c.val_windows, c.batch);
    EXPECT_EQ(again.windows, metrics.model.windows) << name;
    EXPECT_DOUBLE_EQ(again.mse, metrics.model.mse) << name;
    if (std::isfinite(metrics.model.nll)) {
      EXPECT_DOUBLE_EQ(again.nll, metrics.model.nll) << name;
    }
  }
  const nlohmann::json j = nlohmann::json::parse(std::ifstream(tmp.path / "mdn" / "metrics.json"));
  EXPECT_DOUBLE_EQ(j["model"]["val_nll"].get<double>(), mdn.model.nll);
  EXPECT_DOUBLE_EQ(j["constant_velocity"]["val_mse"].get<double>(), mdn.constant_velocity_mse);
  EXPECT_TRUE(j["constant_velocity"]["val_nll"].is_null());
  EXPECT_DOUBLE_EQ(j["previous_frame_gaussian"]["val_nll"].get<double>(), mdn.previous_frame_nll);
  // The train/validation gap: the same measure on as many training windows.
  EXPECT_EQ(mdn.model_on_training.windows, mdn.model.windows);
  EXPECT_TRUE(std::isfinite(mdn.model_on_training.nll));
  EXPECT_NE(mdn.model_on_training.nll, mdn.model.nll);
  EXPECT_DOUBLE_EQ(j["model"]["train_nll"].get<double>(), mdn.model_on_training.nll);
  EXPECT_EQ(j["training_windows"].get<std::size_t>(), mdn.model_on_training.windows);
}

TEST(Training, AnExplodingLossStopsAndKeepsTheLastGoodCheckpoint) {
  test::TempDir tmp;
  TrainConfig c = small_config(50);
  c.optimizer.lr = 1e37;  // overflows float within two steps
  c.optimizer.clip_norm = 0;
  c.checkpoint_every = 1;
  try {
    train(dance_corpus(), "corpus", c, tmp.path / "run", false, [](const StepReport&) {});
    FAIL() << "a NaN loss did not stop training";
  } catch (const TrainingError& e) {
    EXPECT_NE(std::string(e.what()).find("step 2: the loss is"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("(step 1)"), std::string::npos) << e.what();
  }
  const model::LoadedModel m = model::load_model(tmp.path / "run", "latest");
  EXPECT_EQ(m.step, 1);
}

// Denoising training: the network reads a noisy copy, the targets stay clean.
TEST(Training, InputNoiseChangesWhatTheNetworkReadsNotTheTargets) {
  for (bool delta : {false, true}) {
    const nn::ModelLayout layout = nn::make_layout({.input = 75, .hidden = 16, .layers = 2, .mixtures = 3, .delta = delta});
    std::vector<float> params;
    nn::init_parameters(layout, 3, params);
    const int T = 8, B = 2;
    std::vector<float> x(static_cast<std::size_t>(T + 1) * B * 75);
    for (std::size_t i = 0; i < x.size(); ++i) x[i] = std::sin(0.37 * static_cast<double>(i));
    nn::ModelWorkspace<float> ws;
    std::vector<float> g_plain(params.size()), g_same(params.size()), g_noisy(params.size());
    const double plain = nn::model_loss<float>(layout, params.data(), x.data(), T, B, ws, g_plain.data());
    // Reading x itself through `input` is the plain loss, bit for bit.
    const double same = nn::model_loss<float>(layout, params.data(), x.data(), T, B, ws, g_same.data(), nullptr, x.data());
    EXPECT_EQ(plain, same);
    EXPECT_TRUE(g_plain == g_same);
    std::vector<float> noisy(x.begin(), x.begin() + static_cast<std::ptrdiff_t>(T) * B * 75);
    for (std::size_t i = 0; i < noisy.size(); ++i) noisy[i] += 0.1f * std::cos(1.3 * static_cast<double>(i));
    const double with_noise =
        nn::model_loss<float>(layout, params.data(), x.data(), T, B, ws, g_noisy.data(), nullptr, noisy.data());
    EXPECT_NE(plain, with_noise);
    // One step: reading noisy frame 0 against clean frame 1 is the plain
    // loss of the window [noisy 0, x 1], for the delta target too (the
    // motion is measured from the frame read).
    const std::size_t frame = static_cast<std::size_t>(B) * 75;
    std::vector<float> window(noisy.begin(), noisy.begin() + static_cast<std::ptrdiff_t>(frame));
    window.insert(window.end(), x.begin() + static_cast<std::ptrdiff_t>(frame),
                  x.begin() + static_cast<std::ptrdiff_t>(2 * frame));
    EXPECT_EQ(nn::model_loss<float>(layout, params.data(), window.data(), 1, B, ws, nullptr),
              nn::model_loss<float>(layout, params.data(), x.data(), 1, B, ws, nullptr, nullptr, noisy.data()))
        << (delta ? "delta" : "absolute");
  }
}

// Auto-conditioning: the frames of every own segment are what a most-likely
// generation would read, the network's predictions fed back one at a time.
TEST(Training, AutoConditionedFramesAreTheNetworksOwnSamplesFedBack) {
  for (bool delta : {false, true}) {
    TrainConfig c = small_config(1);
    c.model.delta = delta;
    c.seq = 12;
    c.batch = 2;
    c.auto_condition = 3;
    const nn::ModelLayout layout = nn::make_layout(c.model);
    std::vector<float> params;
    nn::init_parameters(layout, 5, params);
    std::vector<float> batch(static_cast<std::size_t>(c.seq + 1) * c.batch * 75);
    for (std::size_t i = 0; i < batch.size(); ++i) batch[i] = std::sin(0.11 * static_cast<double>(i));
    nn::ModelWorkspace<float> ws;
    std::vector<float> input;
    auto_condition_input(layout, params.data(), batch, c, ws, input);
    const std::size_t frame = static_cast<std::size_t>(c.batch) * 75;
    ASSERT_EQ(input.size(), c.seq * frame);
    // Data segments [0, 3), [6, 9) are the window's frames; own segments [3, 6), [9, 12) are not.
    for (int t : {0, 2, 6, 8})
      EXPECT_TRUE(std::equal(input.begin() + t * frame, input.begin() + (t + 1) * frame, batch.begin() + t * frame)) << t;
    for (int t : {3, 5, 9, 11})
      EXPECT_FALSE(std::equal(input.begin() + t * frame, input.begin() + (t + 1) * frame, batch.begin() + t * frame)) << t;
    // Replay frame by frame: frame t of an own segment is read[t-1] (+) the
    // most likely mean of the network's output after reading input[0..t-1].
    nn::ModelWorkspace<float> step_ws;
    nn::RecurrentState<float> state;
    std::vector<float> draw(75);
    double worst = 0;
    for (int t = 0; t + 1 < c.seq; ++t) {
      nn::model_forward<float>(layout, params.data(), input.data() + t * frame, 1, c.batch, step_ws, &state);
      if (((t + 1) / 3) % 2 == 0) continue;
      for (int b = 0; b < c.batch; ++b) {
        std::mt19937_64 rng(1);
        nn::sample_frame(layout.head, step_ws.z.data() + b * layout.head.outputs(), {.most_likely = true}, rng,
                         draw.data());
        for (int d = 0; d < 75; ++d) {
          const float read = input[t * frame + b * 75 + d];
          const float expected = delta ? read + draw[d] : draw[d];
          worst = std::max(worst, static_cast<double>(std::abs(expected - input[(t + 1) * frame + b * 75 + d])));
        }
      }
    }
    EXPECT_LT(worst, 1e-3) << (delta ? "delta" : "absolute") << ": own frames are not the fed-back predictions";
  }
}

// Fine-tuning: --init starts from another run's best weights.
TEST(Training, InitStartsFromAnotherRunsBestWeights) {
  test::TempDir tmp;
  TrainConfig c = small_config(40);
  train(dance_corpus(), "corpus", c, tmp.path / "first", false, [](const StepReport&) {});
  const std::vector<float> best = model::load_model(tmp.path / "first", "best").params;
  TrainConfig tune = small_config(1);
  tune.init = (tmp.path / "first").string();
  tune.optimizer.lr = 1e-12;  // one step that moves nothing measurable: the start shows
  train(dance_corpus(), "corpus", tune, tmp.path / "tuned", false, [](const StepReport&) {});
  const std::vector<float> tuned = weights_of(tmp.path / "tuned");
  ASSERT_EQ(tuned.size(), best.size());
  double worst = 0;
  for (std::size_t i = 0; i < tuned.size(); ++i) worst = std::max(worst, static_cast<double>(std::abs(tuned[i] - best[i])));
  EXPECT_LT(worst, 1e-6);
  std::vector<float> fresh;
  nn::init_parameters(nn::make_layout(c.model), c.seed, fresh);
  EXPECT_FALSE(fresh == best);
  EXPECT_EQ(model::load_model(tmp.path / "tuned", "latest").config["train"]["init"], tune.init);
  // Another model size is refused, naming the option.
  TrainConfig other = small_config(1);
  other.model.hidden = 32;
  other.init = tune.init;
  try {
    train(dance_corpus(), "corpus", other, tmp.path / "other", false, [](const StepReport&) {});
    FAIL() << "a 2x32 run started from 2x16 weights";
  } catch (const ParameterError& e) {
    EXPECT_NE(std::string(e.what()).find("--init"), std::string::npos) << e.what();
  }
}

TEST(Training, BadParametersAreRefused) {
  test::TempDir tmp;
  TrainConfig c = small_config(10);
  c.model.layers = 0;
  EXPECT_THROW(train(dance_corpus(), "corpus", c, tmp.path / "a", false, [](const StepReport&) {}), ParameterError);
  c = small_config(10);
  c.seq = 100000;
  try {
    train(dance_corpus(), "corpus", c, tmp.path / "b", false, [](const StepReport&) {});
    FAIL();
  } catch (const ParameterError& e) {
    EXPECT_NE(std::string(e.what()).find("longer than every training clip"), std::string::npos) << e.what();
  }
  c = small_config(10);
  c.model.input = 12;
  EXPECT_THROW(train(dance_corpus(), "corpus", c, tmp.path / "c", false, [](const StepReport&) {}), ParameterError);
  c = small_config(10);
  c.optimizer.lr = -1;
  EXPECT_THROW(train(dance_corpus(), "corpus", c, tmp.path / "d", false, [](const StepReport&) {}), ParameterError);
  c = small_config(10);
  c.input_noise = -0.1;
  EXPECT_THROW(train(dance_corpus(), "corpus", c, tmp.path / "e", false, [](const StepReport&) {}), ParameterError);
  c = small_config(10);
  c.auto_condition = 4;
  c.tbptt = true;
  EXPECT_THROW(train(dance_corpus(), "corpus", c, tmp.path / "f", false, [](const StepReport&) {}), ParameterError);
  EXPECT_THROW(train(dance_corpus(), "corpus", small_config(10), tmp.path / "none", true, [](const StepReport&) {}),
               InputError);
}

TEST(Optimizer, RmsPropAndAdamStepsMatchTheirFormulas) {
  OptimizerConfig c;
  c.lr = 0.1;
  OptimizerState s;
  std::vector<float> p = {1.f, -2.f}, g = {0.5f, -1.f};
  optimizer_step(c, s, p, g);
  // v = 0.01 g^2; p -= lr g / (sqrt(v) + eps) = lr * sign(g) * 10
  EXPECT_NEAR(p[0], 1.f - 0.1f * 10.f, 1e-5);
  EXPECT_NEAR(p[1], -2.f + 0.1f * 10.f, 1e-5);
  c.kind = OptimizerKind::Adam;
  OptimizerState a;
  p = {1.f};
  g = {3.f};
  optimizer_step(c, a, p, g);
  EXPECT_NEAR(p[0], 1.f - 0.1f, 1e-6) << "Adam's first step is lr * sign(g)";
  std::vector<float> big = {3.f, 4.f};
  EXPECT_NEAR(clip_gradient_norm(big, 1.0), 5.0, 1e-9);
  EXPECT_NEAR(big[0], 0.6f, 1e-5);
  EXPECT_NEAR(big[1], 0.8f, 1e-5);
}

TEST(Windows, TruncatedBpttLanesWalkTheirClips) {
  // A 40-frame ramp: each frame holds its index, so a window's first value says where it starts.
  Sequences s;
  s.dims = 1;
  std::vector<float> ramp(40);
  for (int i = 0; i < 40; ++i) ramp[i] = static_cast<float>(i);
  s.frames = {ramp};
  WindowSampler sampler(s, 11, 1);
  std::vector<float> x;
  std::vector<bool> restarted;
  // A new lane starts at a random window of 11 consecutive frames.
  sampler.sample_sequential(1, x, restarted);
  EXPECT_TRUE(restarted[0]);
  ASSERT_EQ(x.size(), 11u);
  for (int k = 0; k < 11; ++k) EXPECT_EQ(x[k], x[0] + k);
  // From the clip's first frame (as a resumed run's lanes are set), whatever the
  // seed: windows at 0, 10 and 20 fit in 40 frames, each starting at the last
  // one's final frame; the next (30-40) would need a 41st frame, so the lane restarts.
  sampler.set_lanes({{0, 0}});
  for (const float start : {0.f, 10.f, 20.f}) {
    sampler.sample_sequential(1, x, restarted);
    EXPECT_FALSE(restarted[0]) << "the window at frame " << start;
    EXPECT_EQ(x[0], start) << "the next window starts at the last one's final frame";
    EXPECT_EQ(x[10], start + 10);
  }
  sampler.sample_sequential(1, x, restarted);
  EXPECT_TRUE(restarted[0]) << "the clip ran out: the lane restarts";
}

TEST(Windows, SamplingCoversClipsInProportionAndIsReproducible) {
  Sequences s;
  s.dims = 1;
  s.frames = {std::vector<float>(20, 0.f), std::vector<float>(110, 1.f), std::vector<float>(5, 2.f)};
  WindowSampler a(s, 11, 3), b(s, 11, 3);
  EXPECT_EQ(a.positions(), 10u + 100u) << "the 5-frame clip is too short for an 11-frame window";
  std::vector<float> xa, xb;
  int from_long = 0;
  for (int i = 0; i < 200; ++i) {
    a.sample(4, xa);
    b.sample(4, xb);
    ASSERT_EQ(xa, xb);
    for (int k = 0; k < 4; ++k) from_long += xa[k] == 1.f;
    for (float v : xa) EXPECT_NE(v, 2.f);
  }
  EXPECT_NEAR(from_long / 800.0, 100.0 / 110.0, 0.05);
  const std::string saved = a.rng_state();
  a.sample(4, xa);
  b.set_rng_state(saved);
  b.sample(4, xb);
  EXPECT_EQ(xa, xb);
}

}  // namespace
}  // namespace chor::train
