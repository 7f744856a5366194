#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <vector>

#include "common/errors.hpp"
#include "motion/resample.hpp"

namespace chor {
namespace {

using Signal = std::function<double(double)>;  // value at time t seconds

Signal sine(double hz, double amplitude = 1, double phase = 0) {
  return [=](double t) { return amplitude * std::sin(2 * std::numbers::pi * hz * t + phase); };
}

// frames x channels samples of one signal per channel at `fps`.
std::vector<float> sample(const std::vector<Signal>& channels, double fps, std::size_t frames) {
  std::vector<float> x(frames * channels.size());
  for (std::size_t n = 0; n < frames; ++n)
    for (std::size_t c = 0; c < channels.size(); ++c)
      x[n * channels.size() + c] = static_cast<float>(channels[c](static_cast<double>(n) / fps));
  return x;
}

// Largest |y - expected| in channel c over output frames at least `edge`
// seconds from either end of the clip.
double max_error(const std::vector<float>& y, std::size_t channels, std::size_t c, double fps, const Signal& expected,
                 double edge) {
  const std::size_t frames = y.size() / channels;
  const double end = static_cast<double>(frames - 1) / fps;
  double worst = 0;
  std::size_t checked = 0;
  for (std::size_t k = 0; k < frames; ++k) {
    const double t = static_cast<double>(k) / fps;
    if (t < edge || t > end - edge) continue;
    worst = std::max(worst, std::abs(y[k * channels + c] - expected(t)));
    ++checked;
  }
  EXPECT_GT(checked, frames / 2) << "edges left too little to check";
  return worst;
}

const Signal kSilence = [](double) { return 0.0; };

Clip small_clip(std::size_t frames, double fps) {
  Clip clip;
  clip.name = "dancer-01";
  clip.skeleton.names = {"root", "spine", "head"};
  clip.skeleton.parents = {-1, 0, 1};
  clip.skeleton.rest_offsets = {{0, 1, 0}, {0, 0.5, 0}, {0, 0.3, 0}};
  clip.fps = fps;
  clip.source = {"/data/dancer-01.bvh", "bvh", fps};
  std::vector<Signal> channels;
  for (int c = 0; c < 9; ++c) channels.push_back(sine(1 + 0.25 * c, 0.1 * (c + 1), c));
  clip.positions = sample(channels, fps, frames);
  clip.confidence.assign(frames * 3, static_cast<std::uint8_t>(Tracking::Tracked));
  return clip;
}

std::uint8_t conf(const Clip& clip, std::size_t frame, std::size_t joint) {
  return clip.confidence[frame * clip.joints() + joint];
}

constexpr auto kTracked = static_cast<std::uint8_t>(Tracking::Tracked);
constexpr auto kInferred = static_cast<std::uint8_t>(Tracking::Inferred);
constexpr auto kNotTracked = static_cast<std::uint8_t>(Tracking::NotTracked);

}  // namespace

TEST(ResampledFrameCount, KeepsTheDurationAndTheFirstFrame) {
  EXPECT_EQ(resampled_frame_count(121, 120, 30), 31u);  // 1 s exactly: both ends kept
  EXPECT_EQ(resampled_frame_count(2243, 60, 30), 1122u);
  EXPECT_EQ(resampled_frame_count(124, 120, 30), 31u);  // 123/120 s: no room for a 32nd frame
  EXPECT_EQ(resampled_frame_count(125, 120, 30), 32u);
  EXPECT_EQ(resampled_frame_count(10, 30, 60), 19u);
  EXPECT_EQ(resampled_frame_count(100, 30, 25), 83u);
  EXPECT_EQ(resampled_frame_count(1, 120, 30), 1u);
  EXPECT_EQ(resampled_frame_count(0, 120, 30), 0u);
  // 30000/1001 is not exact in binary; the epsilon keeps the last frame.
  EXPECT_EQ(resampled_frame_count(1001, 30000.0 / 1001, 30000.0 / 1001 * 2), 2001u);
}

TEST(ResampleSignal, DownsamplingKeepsAPassbandSine) {
  // 20 s of a 2 Hz sine at 60 fps, two channels with different amplitude and phase.
  const std::vector<Signal> in = {sine(2, 1.0, 0.3), sine(2, 0.25, -1.1)};
  const auto x = sample(in, 60, 1200);
  const auto y = resample_signal(x.data(), 1200, 2, 60, 30);
  ASSERT_EQ(y.size(), resampled_frame_count(1200, 60, 30) * 2);
  EXPECT_LT(max_error(y, 2, 0, 30, in[0], 1.0), 0.01 * 1.0);
  EXPECT_LT(max_error(y, 2, 1, 30, in[1], 1.0), 0.01 * 0.25);
}

TEST(ResampleSignal, DownsamplingRemovesAToneAboveTheNewNyquist) {
  // 20 Hz at 60 fps would alias to 10 Hz at 30 fps if merely decimated.
  const auto x = sample({sine(20, 1.0, 0.7)}, 60, 1200);
  const auto y = resample_signal(x.data(), 1200, 1, 60, 30);
  EXPECT_LT(max_error(y, 1, 0, 30, kSilence, 1.0), 0.02);
}

TEST(ResampleSignal, FourToOneKeepsALowToneAndRemovesAHighOne) {
  // Channel 0 mixes both tones; channel 1 holds only the high one.
  const Signal low = sine(4, 1.0, 0.2), high = sine(25, 0.5, 1.3);
  const std::vector<Signal> in = {[&](double t) { return low(t) + high(t); }, high};
  const auto x = sample(in, 120, 2400);
  const auto y = resample_signal(x.data(), 2400, 2, 120, 30);
  ASSERT_EQ(y.size(), 600u * 2);
  EXPECT_LT(max_error(y, 2, 0, 30, low, 1.0), 0.01);
  EXPECT_LT(max_error(y, 2, 1, 30, kSilence, 1.0), 0.02 * 0.5);
}

TEST(ResampleSignal, UpsamplingMatchesTheAnalyticSine) {
  const Signal s = sine(3, 1.0, 0.5);
  const auto x = sample({s}, 30, 600);
  const auto y = resample_signal(x.data(), 600, 1, 30, 60);
  ASSERT_EQ(y.size(), 1199u);
  EXPECT_LT(max_error(y, 1, 0, 60, s, 1.0), 0.01);
}

TEST(ResampleSignal, ConstantsStayExactEverywhere) {
  const std::vector<Signal> in = {[](double) { return 1.75; }, [](double) { return -0.3; },
                                  [](double) { return 1234.5; }};
  const auto x = sample(in, 120, 500);
  for (double fps_out : {30.0, 29.97, 50.0, 240.0, 0.5}) {  // 0.5: a kernel wider than the clip
    const auto y = resample_signal(x.data(), 500, 3, 120, fps_out);
    ASSERT_EQ(y.size(), resampled_frame_count(500, 120, fps_out) * 3);
    for (std::size_t k = 0; k < y.size() / 3; ++k)
      for (std::size_t c = 0; c < 3; ++c)
        ASSERT_EQ(y[k * 3 + c], x[c]) << "fps_out " << fps_out << " frame " << k << " channel " << c;
  }
}

TEST(ResampleSignal, LinearRampsStayExactAwayFromTheEdges) {
  // A root walking at 1.5 m/s, and a slow drift down; 20 s at 120 fps.
  const std::vector<Signal> in = {[](double t) { return 1.5 * t - 3; }, [](double t) { return 2 - 0.05 * t; }};
  const auto x = sample(in, 120, 2400);
  for (double fps_out : {30.0, 25.0, 240.0}) {
    const auto y = resample_signal(x.data(), 2400, 2, 120, fps_out);
    // Float samples of values up to 27 carry ~2e-6 of rounding; the filter adds little.
    EXPECT_LT(max_error(y, 2, 0, fps_out, in[0], 1.0), 2e-5) << "fps_out " << fps_out;
    EXPECT_LT(max_error(y, 2, 1, fps_out, in[1], 1.0), 2e-6) << "fps_out " << fps_out;
  }
}

TEST(ResampleSignal, HandlesTinyInputs) {
  EXPECT_TRUE(resample_signal(nullptr, 0, 4, 120, 30).empty());
  const std::vector<float> one = {1, 2, 3};
  EXPECT_EQ(resample_signal(one.data(), 1, 3, 120, 30), one);
  EXPECT_EQ(resample_signal(one.data(), 1, 3, 30, 120), one);
  const std::vector<float> two = {0, 10, 4, 14};  // 2 frames x 2 channels, 1/30 s apart
  const auto y = resample_signal(two.data(), 2, 2, 30, 90);
  ASSERT_EQ(y.size(), 4u * 2);
  for (std::size_t k = 0; k < 4; ++k) {
    if (k > 0) {
      EXPECT_GT(y[k * 2], y[(k - 1) * 2]) << k;  // a rising pair stays rising
    }
    EXPECT_GE(y[k * 2], 0) << k;
    EXPECT_LE(y[k * 2], 4) << k;
    EXPECT_FLOAT_EQ(y[k * 2 + 1] - y[k * 2], 10) << k;  // channels do not mix
  }
}

TEST(ResampleSignal, RejectsBadRates) {
  const std::vector<float> x(10, 1.f);
  EXPECT_THROW(resample_signal(x.data(), 10, 1, 0, 30), ParameterError);
  EXPECT_THROW(resample_signal(x.data(), 10, 1, 30, -1), ParameterError);
  EXPECT_THROW(resampled_frame_count(10, std::numeric_limits<double>::infinity(), 30), ParameterError);
  EXPECT_THROW(resampled_frame_count(10, 30, 1e300), ParameterError);
}

TEST(Resample, KeepsTheClipsIdentityAndResamplesPositions) {
  const Clip clip = small_clip(600, 120);
  const Clip out = resample(clip, 30);
  EXPECT_EQ(out.name, clip.name);
  EXPECT_TRUE(out.skeleton.same_joints(clip.skeleton));
  EXPECT_EQ(out.skeleton.rest_offsets, clip.skeleton.rest_offsets);
  EXPECT_EQ(out.source.path, clip.source.path);
  EXPECT_EQ(out.source.format, clip.source.format);
  EXPECT_EQ(out.source.fps, 120);  // still what it was recorded at
  EXPECT_EQ(out.fps, 30);
  EXPECT_EQ(out.frames(), resampled_frame_count(600, 120, 30));
  EXPECT_EQ(out.positions, resample_signal(clip.positions.data(), 600, 9, 120, 30));
  EXPECT_EQ(out.confidence.size(), out.frames() * 3);
  EXPECT_NO_THROW(out.validate());
}

TEST(Resample, ConfidenceTakesTheLeastTrackedFrameInTheWindow) {
  Clip clip = small_clip(120, 120);
  // Output frame 5 at 30 fps sits on input frame 20; its window is frames 18..22.
  clip.confidence[21 * 3 + 1] = kNotTracked;
  clip.confidence[19 * 3 + 0] = kInferred;
  clip.confidence[60 * 3 + 2] = kInferred;  // lands on output frame 15
  const Clip out = resample(clip, 30);
  EXPECT_EQ(conf(out, 5, 0), kInferred);
  EXPECT_EQ(conf(out, 5, 1), kNotTracked);
  EXPECT_EQ(conf(out, 5, 2), kTracked);
  EXPECT_EQ(conf(out, 15, 2), kInferred);
  for (std::size_t k : {3u, 4u, 6u, 7u, 14u, 16u})
    for (std::size_t j = 0; j < 3; ++j) EXPECT_EQ(conf(out, k, j), kTracked) << "frame " << k << " joint " << j;
}

TEST(Resample, UpsampledConfidenceFollowsTheNearestFrame) {
  Clip clip = small_clip(30, 30);
  clip.confidence[10 * 3 + 2] = kNotTracked;
  const Clip out = resample(clip, 90);  // output frame 30 sits on input frame 10
  EXPECT_EQ(conf(out, 30, 2), kNotTracked);
  EXPECT_EQ(conf(out, 31, 2), kNotTracked);  // 1/90 s after: still nearest to 10
  EXPECT_EQ(conf(out, 32, 2), kTracked);     // nearest to 11
  EXPECT_EQ(conf(out, 28, 2), kTracked);     // nearest to 9
  EXPECT_EQ(conf(out, 30, 1), kTracked);
}

TEST(Resample, ClipWithoutConfidenceStaysWithout) {
  Clip clip = small_clip(100, 60);
  clip.confidence.clear();
  const Clip out = resample(clip, 30);
  EXPECT_TRUE(out.confidence.empty());
  EXPECT_EQ(out.frames(), 50u);
}

TEST(Resample, SameRateIsAnExactCopy) {
  Clip clip = small_clip(50, 30);
  clip.confidence[7] = kInferred;
  const Clip out = resample(clip, 30);
  EXPECT_EQ(out.positions, clip.positions);
  EXPECT_EQ(out.confidence, clip.confidence);
  EXPECT_EQ(out.fps, 30);
  EXPECT_EQ(out.name, clip.name);
}

TEST(Resample, RejectsBadRates) {
  const Clip clip = small_clip(50, 30);
  EXPECT_THROW(resample(clip, 0), ParameterError);
  EXPECT_THROW(resample(clip, -30), ParameterError);
  EXPECT_THROW(resample(clip, std::numeric_limits<double>::quiet_NaN()), ParameterError);
  EXPECT_THROW(resample(clip, std::numeric_limits<double>::infinity()), ParameterError);
  Clip bad = clip;
  bad.fps = 0;
  EXPECT_THROW(resample(bad, 30), ParameterError);
  bad.fps = -60;
  EXPECT_THROW(resample(bad, 30), ParameterError);
}

}  // namespace chor
