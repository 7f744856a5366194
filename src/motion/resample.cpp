#include "motion/resample.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <utility>

#include <fmt/format.h>

#include "common/errors.hpp"

namespace chor {
namespace {

// Where the gain is one half, as a fraction of the lower Nyquist rate; the
// Blackman skirt runs from ~1 at 0.73 x to ~1e-4 at 1.07 x, so little that
// would alias gets through.
constexpr double kPassFraction = 0.9;
// Kernel half-width in zero crossings of the sinc: longer is sharper but slower.
constexpr double kZeroCrossings = 16;
// Slack for rounding when frame times are compared.
constexpr double kTimeEps = 1e-9;

void check_rate(double fps, const char* what) {
  if (!(fps > 0) || !std::isfinite(fps))
    throw ParameterError(fmt::format("resample: {} must be a positive finite frame rate, got {}", what, fps));
}

// cos and sin of a + i * step for i = 0, 1, ...: a rotation per step, so
// that a tap costs a few multiplies instead of three trigonometric calls.
struct Phasor {
  double c, s;
  double step_c, step_s;

  Phasor(double a, double step) : c(std::cos(a)), s(std::sin(a)), step_c(std::cos(step)), step_s(std::sin(step)) {}
  void advance() {
    const double next_c = c * step_c - s * step_s;
    s = s * step_c + c * step_s;
    c = next_c;
  }
};

// w(d) = sinc(r d) * blackman(d / half_width), d in input samples; r is the
// cutoff as a fraction of the input Nyquist rate.
struct Kernel {
  double r;
  double half_width;

  Kernel(double fps_in, double fps_out)
      : r(kPassFraction * std::min(1.0, fps_out / fps_in)), half_width(kZeroCrossings / r) {}

  // Appends w(d0), w(d0 - 1), ..., `count` values, to `out`.
  void evaluate(double d0, std::size_t count, std::vector<double>& out) const {
    constexpr double pi = std::numbers::pi;
    Phasor sine(pi * r * d0, -pi * r);                      // sin(pi r d), for the sinc
    Phasor window(pi * d0 / half_width, -pi / half_width);  // cos(pi d / half_width), for the window
    for (std::size_t i = 0; i < count; ++i, sine.advance(), window.advance()) {
      const double x = pi * r * (d0 - static_cast<double>(i));
      // Near zero the rotated sine has lost its relative precision; the series has not.
      const double sinc = std::abs(x) < 1e-4 ? 1 - x * x / 6 : sine.s / x;
      const double cw = window.c;
      const double blackman = 0.42 + 0.5 * cw + 0.08 * (2 * cw * cw - 1);
      out.push_back(sinc * std::max(blackman, 0.0));
    }
  }
};

// Input samples [first, first + weights.size()) and their normalised weights
// for one output frame.
struct Taps {
  std::size_t first = 0;
  std::vector<double> weights;
};

void compute_taps(const Kernel& kernel, double u, std::size_t frames_in, Taps& taps) {
  const double last = static_cast<double>(frames_in - 1);
  const double lo = std::clamp(std::ceil(u - kernel.half_width), 0.0, last);
  const double hi = std::clamp(std::floor(u + kernel.half_width), 0.0, last);
  taps.first = static_cast<std::size_t>(lo);
  taps.weights.clear();  // keeps its capacity: no allocation after the first frame
  kernel.evaluate(u - lo, static_cast<std::size_t>(hi - lo) + 1, taps.weights);
  // Renormalising keeps constants exact and stands in for the samples missing
  // past the clip's ends. The sum cannot vanish: the central lobe is always in.
  double sum = 0;
  for (const double w : taps.weights) sum += w;
  for (double& w : taps.weights) w /= sum;
}

// acc[c] += sum_i w[i] * x[(first + i) * channels + c]. Whole rows at a time
// read the input contiguously; four rows per pass touch acc a quarter as often.
void accumulate_rows(const float* x, std::size_t channels, const Taps& taps, std::vector<double>& acc) {
  const std::vector<double>& w = taps.weights;
  double* a = acc.data();
  std::size_t i = 0;
  for (; i + 4 <= w.size(); i += 4) {
    const float* r0 = x + (taps.first + i) * channels;
    const float *r1 = r0 + channels, *r2 = r1 + channels, *r3 = r2 + channels;
    const double w0 = w[i], w1 = w[i + 1], w2 = w[i + 2], w3 = w[i + 3];  // locals: a[] might alias w[]
    for (std::size_t c = 0; c < channels; ++c) a[c] += (w0 * r0[c] + w1 * r1[c]) + (w2 * r2[c] + w3 * r3[c]);
  }
  for (; i < w.size(); ++i) {
    const float* row = x + (taps.first + i) * channels;
    const double wi = w[i];
    for (std::size_t c = 0; c < channels; ++c) a[c] += wi * row[c];
  }
}

// Input frames within +-half of an output period of position u, and at least
// the nearest one, as [lo, hi].
std::pair<std::size_t, std::size_t> confidence_window(double u, double half_period, std::size_t frames_in) {
  const double last = static_cast<double>(frames_in - 1);
  const double nearest = std::clamp(std::round(u), 0.0, last);
  const double lo = std::clamp(std::min(std::ceil(u - half_period - kTimeEps), nearest), 0.0, last);
  const double hi = std::clamp(std::max(std::floor(u + half_period + kTimeEps), nearest), 0.0, last);
  return {static_cast<std::size_t>(lo), static_cast<std::size_t>(hi)};
}

// Per joint, the least confident tracking state near each output frame.
// NotTracked < Inferred < Tracked, so the minimum value is the least confident.
std::vector<std::uint8_t> resample_confidence(const std::vector<std::uint8_t>& conf, std::size_t frames_in,
                                              std::size_t joints, double fps_in, double fps_out,
                                              std::size_t frames_out) {
  std::vector<std::uint8_t> out(frames_out * joints);
  const double step = fps_in / fps_out;
  for (std::size_t k = 0; k < frames_out; ++k) {
    const auto [lo, hi] = confidence_window(static_cast<double>(k) * step, 0.5 * step, frames_in);
    std::uint8_t* dst = out.data() + k * joints;
    std::copy_n(conf.data() + lo * joints, joints, dst);
    for (std::size_t n = lo + 1; n <= hi; ++n) {
      const std::uint8_t* src = conf.data() + n * joints;
      for (std::size_t j = 0; j < joints; ++j) dst[j] = std::min(dst[j], src[j]);
    }
  }
  return out;
}

void check_arrays(const Clip& clip) {
  if (clip.positions.size() != clip.frames() * clip.joints() * 3)
    throw std::logic_error("resample: positions are not frames x joints x 3");
  if (!clip.confidence.empty() && clip.confidence.size() != clip.frames() * clip.joints())
    throw std::logic_error("resample: confidence is not frames x joints");
}

}  // namespace

std::size_t resampled_frame_count(std::size_t frames_in, double fps_in, double fps_out) {
  check_rate(fps_in, "input rate");
  check_rate(fps_out, "output rate");
  if (frames_in == 0) return 0;
  const double last = std::floor(static_cast<double>(frames_in - 1) * fps_out / fps_in + kTimeEps);
  // Beyond 2^53 the count is not even representable; no clip gets near it honestly.
  if (!(last < 9e15)) throw ParameterError(fmt::format("resample: output rate {} is too high", fps_out));
  return static_cast<std::size_t>(last) + 1;
}

std::vector<float> resample_signal(const float* x, std::size_t frames_in, std::size_t channels, double fps_in,
                                   double fps_out) {
  const std::size_t frames_out = resampled_frame_count(frames_in, fps_in, fps_out);
  std::vector<float> out(frames_out * channels);
  if (out.empty()) return out;

  const Kernel kernel(fps_in, fps_out);
  const double step = fps_in / fps_out;
  Taps taps;
  // Room for the widest kernel, or for the whole clip if that is shorter.
  const double widest = std::min(2 * kernel.half_width + 2, static_cast<double>(frames_in));
  taps.weights.reserve(static_cast<std::size_t>(widest));
  std::vector<double> acc(channels);
  for (std::size_t k = 0; k < frames_out; ++k) {
    compute_taps(kernel, static_cast<double>(k) * step, frames_in, taps);
    std::fill(acc.begin(), acc.end(), 0.0);
    accumulate_rows(x, channels, taps, acc);
    float* dst = out.data() + k * channels;
    for (std::size_t c = 0; c < channels; ++c) dst[c] = static_cast<float>(acc[c]);
  }
  return out;
}

Clip resample(const Clip& clip, double fps_out) {
  check_rate(fps_out, "output rate");
  if (!(clip.fps > 0) || !std::isfinite(clip.fps))
    throw ParameterError(fmt::format("resample: clip '{}' has frame rate {}", clip.name, clip.fps));
  if (std::abs(clip.fps - fps_out) < 1e-9 * fps_out) return clip;
  check_arrays(clip);

  Clip out;
  out.name = clip.name;
  out.skeleton = clip.skeleton;
  out.source = clip.source;
  out.fps = fps_out;
  const std::size_t frames_in = clip.frames();
  out.positions = resample_signal(clip.positions.data(), frames_in, clip.joints() * 3, clip.fps, fps_out);
  if (!clip.confidence.empty()) {
    const std::size_t frames_out = resampled_frame_count(frames_in, clip.fps, fps_out);
    out.confidence = resample_confidence(clip.confidence, frames_in, clip.joints(), clip.fps, fps_out, frames_out);
  }
  return out;
}

}  // namespace chor
