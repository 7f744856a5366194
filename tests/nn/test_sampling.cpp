#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "nn/model.hpp"

namespace chor::nn {
namespace {

// Two components in 2-D: logits (0, log 3) -> weights 1/4, 3/4; sigma e^-1 and 1.
const HeadShape kShape{1, 2, 2, false, std::log(1e-4)};
const std::vector<double> kZ = {0.0, std::log(3.0), -1.0, 0.0, 5.0, 5.0, -5.0, 1.0};

TEST(Sampling, UnbiasedSamplesFollowTheMixture) {
  std::mt19937_64 rng(1);
  double second = 0, sum_x = 0, sum_xx = 0;
  const int n = 40000;
  std::vector<double> out(2);
  for (int i = 0; i < n; ++i) {
    sample_frame(kShape, kZ.data(), {}, rng, out.data());
    if (out[0] < 0) {  // component 2: mean (-5, 1), sigma 1
      ++second;
      sum_x += out[1];
      sum_xx += out[1] * out[1];
    }
  }
  EXPECT_NEAR(second / n, 0.75, 0.01);
  const double mean = sum_x / second, var = sum_xx / second - mean * mean;
  EXPECT_NEAR(mean, 1.0, 0.02);
  EXPECT_NEAR(var, 1.0, 0.03);
}

// Correlated noise (noise_frames > 0): each frame's draw still follows the
// mixture (weights and the component's Gaussian), but a stream keeps its
// component for many frames and its offsets change smoothly, so the third
// differences that make jerk shrink far below independent draws'.
TEST(Sampling, CorrelatedNoiseKeepsTheMixtureAndSmoothsTheDraws) {
  std::mt19937_64 rng(1);
  SamplingNoise noise(2, 12, rng);
  const int n = 200000;
  double second = 0, sum_x = 0, sum_xx = 0, switches = 0, jerk = 0;
  std::vector<double> out(2), before(2);
  std::vector<double> ys;
  std::vector<bool> in_second;
  for (int i = 0; i < n; ++i) {
    noise.advance(rng);
    sample_frame(kShape, kZ.data(), {.noise_frames = 12}, noise, out.data());
    if (i > 0 && (out[0] < 0) != (before[0] < 0)) ++switches;
    if (out[0] < 0) {
      ++second;
      sum_x += out[1];
      sum_xx += out[1] * out[1];
    }
    ys.push_back(out[1]);
    in_second.push_back(out[0] < 0);
    before = out;
  }
  EXPECT_NEAR(second / n, 0.75, 0.03) << "the weights still pick the components";
  const double mean = sum_x / second, var = sum_xx / second - mean * mean;
  EXPECT_NEAR(mean, 1.0, 0.05);
  EXPECT_NEAR(var, 1.0, 0.1) << "within a component, the draw still has its sigma";
  EXPECT_LT(switches / n, 0.05) << "a stream keeps its component for many frames";
  // Third differences of the second dimension within component 2 (sigma 1):
  // independent draws give a variance of 20.
  double count = 0;
  for (int i = 3; i < n; ++i) {
    if (!(in_second[i] && in_second[i - 1] && in_second[i - 2] && in_second[i - 3])) continue;
    const double d3 = ys[i] - 3 * ys[i - 1] + 3 * ys[i - 2] - ys[i - 3];
    jerk += d3 * d3;
    ++count;
  }
  EXPECT_LT(jerk / count, 0.05) << "independent draws: 20 (this process: about 0.005)";

  std::mt19937_64 a(7), b(7);
  SamplingNoise na(2, 12, a), nb(2, 12, b);
  std::vector<double> x(2), y(2);
  for (int i = 0; i < 50; ++i) {
    na.advance(a);
    nb.advance(b);
    sample_frame(kShape, kZ.data(), {.noise_frames = 12}, na, x.data());
    sample_frame(kShape, kZ.data(), {.noise_frames = 12}, nb, y.data());
    ASSERT_EQ(x, y) << "the same seed draws the same numbers";
  }
}

// ComponentBlend by hand on kZ (means (5, 5) and (-5, 1), sigmas e^-1 and 1),
// drawn with the normals (1, -1): a switch from component 0 to 1 starts
// exactly where component 0 would have drawn, fades by exp(-1/8) a frame, and
// a one-frame flicker and back moves the draw (1 - e^-1/8) of the jump.
TEST(Sampling, ComponentBlendFadesASwitchInAndAFlickerMovesLittle) {
  const double n[2] = {1, -1}, decay = std::exp(-1.0 / 8), e1 = std::exp(-1.0);
  const SamplingControls ctl{.noise_frames = 12, .blend_frames = 8};
  auto drawn = [&](int k) {  // what component k draws with the normals
    return k == 0 ? std::vector<double>{5 + e1, 5 - e1} : std::vector<double>{-5 + 1, 1 - 1};
  };
  ComponentBlend blend(2, 8);
  std::vector<double> out = drawn(0);
  blend.apply(kShape, kZ.data(), ctl, n, 0, out.data());
  EXPECT_EQ(out, drawn(0)) << "no switch: nothing carried";
  out = drawn(1);
  blend.apply(kShape, kZ.data(), ctl, n, 1, out.data());
  EXPECT_NEAR(out[0], 5 + e1, 1e-12) << "the switch starts where component 0 would have drawn";
  EXPECT_NEAR(out[1], 5 - e1, 1e-12);
  EXPECT_EQ(blend.component(), 1);
  for (int t = 1; t <= 40; ++t) {
    out = drawn(1);
    blend.apply(kShape, kZ.data(), ctl, n, 1, out.data());
    EXPECT_NEAR(out[0], -4 + (9 + e1) * std::pow(decay, t), 1e-9) << "frame " << t << " after the switch";
    EXPECT_NEAR(out[1], 0 + (5 - e1) * std::pow(decay, t), 1e-9);
  }
  ComponentBlend flicker(2, 8);
  std::vector<double> steps;
  for (int k : {0, 1, 0}) {
    out = drawn(k);
    flicker.apply(kShape, kZ.data(), ctl, n, k, out.data());
    steps.push_back(out[0]);
  }
  EXPECT_NEAR(steps[1], steps[0], 1e-12);
  EXPECT_NEAR(steps[2] - steps[0], -(9 + e1) * (1 - decay), 1e-9) << "unblended: 0, then 9.4 and back";
}

// Through sample_frame with correlated noise: without a blend a switch jumps
// the 10.8 between the means in one frame; with one no frame moves far.
TEST(Sampling, BlendedSwitchesNeverJump) {
  for (double blend_frames : {0.0, 8.0}) {
    std::mt19937_64 rng(3);
    SamplingNoise noise(2, 12, rng);
    ComponentBlend blend(2, 8);
    const SamplingControls ctl{.noise_frames = 12, .blend_frames = blend_frames};
    std::vector<double> out(2), before(2);
    double largest = 0;
    int switches = 0;
    for (int i = 0; i < 20000; ++i) {
      noise.advance(rng);
      const int was = blend.component();
      sample_frame(kShape, kZ.data(), ctl, noise, out.data(), blend_frames > 0 ? &blend : nullptr);
      if (i > 0) largest = std::max(largest, std::hypot(out[0] - before[0], out[1] - before[1]));
      if (blend_frames > 0 && i > 0 && blend.component() != was) ++switches;
      before = out;
    }
    if (blend_frames == 0) {
      EXPECT_GT(largest, 8) << "a switch jumps between the means";
    } else {
      EXPECT_GT(switches, 10) << "the components still switch";
      EXPECT_LT(largest, 3) << "but the draw moves smoothly through each switch";
    }
  }
}

TEST(Sampling, ControlsBiasTheDraw) {
  std::mt19937_64 rng(2);
  std::vector<double> out(2);
  sample_frame(kShape, kZ.data(), {.most_likely = true}, rng, out.data());
  EXPECT_EQ(out, (std::vector<double>{-5.0, 1.0})) << "the most likely component's mean";
  int second = 0;
  for (int i = 0; i < 2000; ++i) {
    sample_frame(kShape, kZ.data(), {.temperature = 0.05}, rng, out.data());
    second += out[0] < 0;
  }
  EXPECT_EQ(second, 2000) << "a low temperature all but always takes the heavier component";
  double spread = 0;
  for (int i = 0; i < 2000; ++i) {
    sample_frame(kShape, kZ.data(), {.temperature = 0.05, .sigma_scale = 0.0}, rng, out.data());
    spread += std::abs(out[1] - 1.0);
  }
  EXPECT_EQ(spread, 0.0) << "sigma scale 0 returns the component's mean";
}

// Tempering each component's density by tau = 1/2: weights go as
// pi_k^2 sigma_k^(2 (1 - 2)) over the 2 dimensions, (1/16) e^2 against 9/16,
// so the wide component 2 keeps 0.549 of the draws (not 0.75); every width
// scales by sqrt(1/2), so component 2's variance is 1/2.
TEST(Sampling, ComponentTemperatureTempersEachComponentsDensity) {
  std::mt19937_64 rng(3);
  const int n = 60000;
  double second = 0, sum_x = 0, sum_xx = 0;
  std::vector<double> out(2);
  for (int i = 0; i < n; ++i) {
    sample_frame(kShape, kZ.data(), {.component_temperature = 0.5}, rng, out.data());
    if (out[0] < 0) {
      ++second;
      sum_x += out[1];
      sum_xx += out[1] * out[1];
    }
  }
  const double w1 = std::exp(2.0) / 16, w2 = 9.0 / 16;
  EXPECT_NEAR(second / n, w2 / (w1 + w2), 0.01);
  const double mean = sum_x / second, var = sum_xx / second - mean * mean;
  EXPECT_NEAR(mean, 1.0, 0.02);
  EXPECT_NEAR(var, 0.5, 0.02);
  // Above 1 the wide component gains: tau = 2 gives pi_k^(1/2) sigma_k^(2 * 1/2).
  second = 0;
  for (int i = 0; i < n; ++i) {
    sample_frame(kShape, kZ.data(), {.component_temperature = 2}, rng, out.data());
    second += out[0] < 0;
  }
  const double v1 = 0.5 * std::exp(-1.0), v2 = std::sqrt(0.75);
  EXPECT_NEAR(second / n, v2 / (v1 + v2), 0.01);
  // 1 is off: the same numbers give the same draws as the default.
  std::mt19937_64 a(4), b(4);
  std::vector<double> x(2), y(2);
  for (int i = 0; i < 100; ++i) {
    sample_frame(kShape, kZ.data(), {}, a, x.data());
    sample_frame(kShape, kZ.data(), {.component_temperature = 1}, b, y.data());
    ASSERT_EQ(x, y);
  }
}

// With a diagonal head, the width that reweights a component is the product
// of its sigmas over every dimension.
TEST(Sampling, ComponentTemperatureUsesEveryDiagonalSigma) {
  const HeadShape diagonal{1, 2, 2, true, std::log(1e-4)};
  // logits (0, 0); component 1 sigmas (e^-1, e^-1), component 2 (1, e^-2); means as kZ.
  const std::vector<double> z = {0.0, 0.0, -1.0, -1.0, 0.0, -2.0, 5.0, 5.0, -5.0, 1.0};
  std::mt19937_64 rng(5);
  double second = 0;
  const int n = 40000;
  std::vector<double> out(2);
  for (int i = 0; i < n; ++i) {
    sample_frame(diagonal, z.data(), {.component_temperature = 0.5}, rng, out.data());
    second += out[0] < 0;
  }
  EXPECT_NEAR(second / n, 0.5, 0.01) << "equal sigma products (e^-2 each): equal weights still";
}

TEST(Sampling, SameSeedSameFrames) {
  std::mt19937_64 a(9), b(9);
  std::vector<double> x(2), y(2);
  for (int i = 0; i < 100; ++i) {
    sample_frame(kShape, kZ.data(), {}, a, x.data());
    sample_frame(kShape, kZ.data(), {}, b, y.data());
    ASSERT_EQ(x, y);
  }
}

TEST(Sampling, StepwiseForwardEqualsTheWholeWindow) {
  // Generation runs the network a frame at a time, carrying the state: it must
  // give exactly the outputs of one pass over the window.
  const ModelLayout L = make_layout({.input = 3, .hidden = 6, .layers = 2, .mixtures = 2});
  std::vector<double> params;
  init_parameters(L, 4, params);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  const int steps = 6, batch = 2;
  std::vector<double> x(static_cast<std::size_t>(steps) * batch * 3);
  for (double& v : x) v = u(rng);
  ModelWorkspace<double> whole, step;
  model_forward<double>(L, params.data(), x.data(), steps, batch, whole, nullptr);
  RecurrentState<double> state;
  const std::size_t out = static_cast<std::size_t>(L.head.outputs()) * batch;
  for (int t = 0; t < steps; ++t) {
    model_forward<double>(L, params.data(), x.data() + t * batch * 3, 1, batch, step, &state);
    for (std::size_t i = 0; i < out; ++i) ASSERT_NEAR(step.z[i], whole.z[t * out + i], 1e-12) << t;
  }
}

}  // namespace
}  // namespace chor::nn
