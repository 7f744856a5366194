// A model that reads more than it predicts (ModelConfig::condition, issue 16's
// partner model): each frame read is [own (input) | condition], the targets
// are the own values of the next frames alone. Its gradients are checked in
// test_gradients.cpp, its kernels in test_kernels.cpp; here what it reads and
// what it predicts.
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "common/errors.hpp"
#include "nn/head.hpp"
#include "nn/model.hpp"

namespace chor::nn {
namespace {

constexpr int kOwn = 3, kCondition = 2, kWidth = kOwn + kCondition, kSteps = 5, kBatch = 2;

ModelConfig conditioned(bool delta, HeadKind head = HeadKind::Mdn) {
  return {.input = kOwn, .hidden = 6, .layers = 2, .mixtures = 2, .delta = delta, .head = head,
          .condition = kCondition};
}

std::vector<double> random_window(int frames, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0, 1);
  std::vector<double> v(static_cast<std::size_t>(frames) * kBatch * kWidth);
  for (double& e : v) e = n(rng);
  return v;
}

// Sets the condition columns of frame t of every window to `value`.
void set_condition(std::vector<double>& x, int t, double value) {
  for (int b = 0; b < kBatch; ++b)
    for (int k = kOwn; k < kWidth; ++k) x[(static_cast<std::size_t>(t) * kBatch + b) * kWidth + k] = value;
}

struct Pass {
  double loss;
  std::vector<double> z, grads;
};

Pass run(const ModelLayout& layout, const std::vector<double>& params, const std::vector<double>& x) {
  ModelWorkspace<double> ws;
  Pass p{0, {}, std::vector<double>(params.size(), 0.0)};
  p.loss = model_loss(layout, params.data(), x.data(), kSteps, kBatch, ws, p.grads.data());
  p.z = ws.z;
  return p;
}

TEST(ConditionedModel, TheConditionChangesTheLossAndTheOutputs) {
  const ModelLayout layout = make_layout(conditioned(false));
  std::vector<double> params;
  init_parameters(layout, 3, params);
  std::vector<double> x = random_window(kSteps + 1, 1);
  const Pass before = run(layout, params, x);
  set_condition(x, 1, 2.5);  // a frame the network reads, own values untouched
  const Pass after = run(layout, params, x);
  EXPECT_NE(after.loss, before.loss);
  double moved = 0;
  for (std::size_t i = 0; i < before.z.size(); ++i) moved += std::abs(after.z[i] - before.z[i]);
  EXPECT_GT(moved, 1e-6) << "the head's outputs depend on the condition read";
  // Outputs at steps before frame 1 are read do not move: the network is causal.
  for (std::size_t i = 0; i < static_cast<std::size_t>(kBatch) * layout.head.outputs(); ++i)
    EXPECT_EQ(after.z[i], before.z[i]) << i;
}

TEST(ConditionedModel, TheLastFramesConditionIsNeverRead) {
  // x[T] is only a target, and targets are its own values: its condition
  // columns change nothing at all.
  for (bool delta : {false, true}) {
    const ModelLayout layout = make_layout(conditioned(delta));
    std::vector<double> params;
    init_parameters(layout, 4, params);
    std::vector<double> x = random_window(kSteps + 1, 2);
    const Pass before = run(layout, params, x);
    set_condition(x, kSteps, 1e3);
    const Pass after = run(layout, params, x);
    EXPECT_EQ(after.loss, before.loss) << "delta " << delta;
    EXPECT_TRUE(after.z == before.z) << "delta " << delta;
    EXPECT_TRUE(after.grads == before.grads) << "delta " << delta;
  }
}

// model_loss equals the head's loss of the own values of x[1..T] (minus the
// frame read's, with a delta target) after a forward pass over x[0..T-1].
TEST(ConditionedModel, TargetsAreTheOwnValuesOfTheNextFrames) {
  for (HeadKind head : {HeadKind::Mdn, HeadKind::Mse})
    for (bool delta : {false, true}) {
      const ModelLayout layout = make_layout(conditioned(delta, head));
      std::vector<double> params;
      init_parameters(layout, 5, params);
      const std::vector<double> x = random_window(kSteps + 1, 6), read = random_window(kSteps, 7);
      ModelWorkspace<double> ws;
      const double loss = model_loss<double>(layout, params.data(), x.data(), kSteps, kBatch, ws,
                                     static_cast<double*>(nullptr), nullptr, read.data());
      ModelWorkspace<double> forward;
      model_forward<double>(layout, params.data(), read.data(), kSteps, kBatch, forward, nullptr);
      const int rows = kSteps * kBatch;
      std::vector<double> target(static_cast<std::size_t>(rows) * kOwn);
      for (int r = 0; r < rows; ++r)
        for (int d = 0; d < kOwn; ++d) {
          const double next = x[static_cast<std::size_t>(r + kBatch) * kWidth + d];
          target[r * kOwn + d] = delta ? next - read[static_cast<std::size_t>(r) * kWidth + d] : next;
        }
      const double* z = forward.z.data();
      double* no_gradient = nullptr;
      const double sum = head == HeadKind::Mdn ? mdn_nll(layout.head, z, target.data(), rows, no_gradient, 1.0)
                                               : mse_loss(layout.head, z, target.data(), rows, no_gradient, 1.0);
      const double expected = sum / rows;
      EXPECT_NEAR(loss, expected, 1e-12 * std::abs(expected)) << "delta " << delta;
      // Point predictions: c values a row, a delta's offsets from the own values read.
      const std::vector<double>& predicted = point_predictions(layout, read.data(), kSteps, kBatch, ws);
      ASSERT_EQ(predicted.size(), static_cast<std::size_t>(rows) * kOwn);
      std::vector<double> mean(predicted.size());
      point_prediction(layout.head, forward.z.data(), rows, mean.data());
      for (int r = 0; r < rows; ++r)
        for (int d = 0; d < kOwn; ++d)
          EXPECT_DOUBLE_EQ(predicted[r * kOwn + d],
                           mean[r * kOwn + d] + (delta ? read[static_cast<std::size_t>(r) * kWidth + d] : 0.0));
    }
}

TEST(ConditionedModel, ValidateNamesTheField) {
  auto error_of = [](const ModelConfig& config) -> std::string {
    try {
      config.validate();
    } catch (const ParameterError& e) {
      return e.what();
    }
    return "";
  };
  ModelConfig config = conditioned(false);
  EXPECT_EQ(error_of(config), "");
  for (int bad : {-1, 100001}) {
    config.condition = bad;
    EXPECT_EQ(error_of(config).rfind("condition:", 0), 0u) << bad << ": " << error_of(config);
  }
  config = {.input = 75, .hidden = 8192, .layers = 1, .mixtures = 1, .condition = 100000};
  EXPECT_EQ(error_of(config).rfind("condition:", 0), 0u) << "layer 0 too large: " << error_of(config);
}

TEST(ConditionedModel, WithoutAConditionTheModelReadsWhatItPredicts) {
  ModelConfig config = conditioned(false);
  config.condition = 0;
  const ModelLayout plain = make_layout(config);
  EXPECT_EQ(config.read_width(), kOwn);
  EXPECT_EQ(plain.find("rnn.layers.0.weight_ih")->shape, (std::vector<std::size_t>{24, kOwn}));
  config.condition = kCondition;
  const ModelLayout wide = make_layout(config);
  EXPECT_EQ(wide.find("rnn.layers.0.weight_ih")->shape, (std::vector<std::size_t>{24, kWidth}));
  EXPECT_EQ(wide.parameters - plain.parameters, 24u * kCondition) << "only layer 0's W_ih grows";
  EXPECT_EQ(wide.head.outputs(), plain.head.outputs());
}

}  // namespace
}  // namespace chor::nn
