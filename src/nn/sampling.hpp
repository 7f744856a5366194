// Sampling the MDN's output: one frame for one stream, from the mixture
// the head gives (the paper's unbiased sampling, or the controls below), with
// fresh random numbers or with numbers correlated over time; the widths'
// schedule over a generation.
#pragma once
#include <random>
#include <vector>

#include "nn/head.hpp"

namespace chor::nn {

// Draws one frame [c] from the head's output z for one stream: a component
// from softmax(alpha logits / temperature), then its Gaussian with sigma
// scaled by sigma_scale (1, 1: the paper's unbiased sampling). For the
// regression head, z itself.
struct SigmaKey {
  double seconds, factor;
  bool operator==(const SigmaKey&) const = default;
};
// The schedule's factor at `seconds` (1 for an empty schedule). A repeating
// schedule starts over every time its last key's time has passed.
double sigma_factor_at(const std::vector<SigmaKey>& schedule, double seconds, bool repeat = false);

struct SamplingControls {
  double temperature = 1.0;
  double sigma_scale = 1.0;
  bool most_likely = false;  // take the most likely component's mean
  // 0: every frame's draws are independent (the paper's). N > 0: the random
  // numbers behind the draws are correlated over about N frames
  // (SamplingNoise), so a stream keeps its component and its offsets from the
  // means change smoothly; each frame's draw still has the MDN's distribution.
  double noise_frames = 0;
  // Each component's density raised to 1/component_temperature and the
  // mixture renormalized, (pi_k N_k)^(1/tau): every width scales by sqrt(tau)
  // and component k's weight by pi_k^(1/tau - 1) times the product of its
  // sigmas^(1 - 1/tau), so below 1 the narrow, confident components gain and
  // every Gaussian tightens; above 1 the wide ones gain. 1: off.
  double component_temperature = 1.0;
  // A factor on sigma_scale that changes over the generation: keys (seconds
  // since the prime, factor), piecewise linear, held beyond the first and
  // last. Empty: constant. The generator applies it frame by frame
  // (sigma_factor_at); sample_frame reads sigma_scale only.
  std::vector<SigmaKey> sigma_schedule{};
  bool sigma_repeat = false;  // the schedule loops, its period its last key's time
  // 0: a stream that switches mixture component jumps to the new one's mean
  // in one frame (the paper's). N > 0 (with noise_frames > 0): the switch is
  // faded in over about N frames (ComponentBlend): correlated draws flicker
  // between components near a boundary of the weights, and each flicker moved
  // the root 4-9 cm up or down for one frame (issue 30: jerk spikes of 5-10x
  // real dance's in 1 % of frames, and a dancer that bobs off the floor).
  double blend_frames = 0;
};
template <typename T>
void sample_frame(const HeadShape& head, const T* z, const SamplingControls& controls, std::mt19937_64& rng, T* out);

// The random numbers one stream samples with when they are correlated over
// time: for the component and each dimension, a standard normal that is
// the output of two cascaded first-order filters of white noise (rho =
// exp(-1/N)), scaled to unit variance. Its spectrum falls as 1/f^4, so the
// frame-to-frame jitter of independent draws (whose third differences are
// what made generated dance jerk at 10x real dance's) is gone while every
// frame's draw keeps the MDN's distribution. Allocates only when constructed.
class SamplingNoise {
 public:
  SamplingNoise(int dims, double frames, std::mt19937_64& rng);
  void advance(std::mt19937_64& rng);  // the next frame's numbers
  double component_uniform() const;    // in (0, 1): picks the mixture component
  const double* normals() const { return out_.data() + 1; }  // [dims]
 private:
  double rho_, drive_, scale_;
  std::vector<double> first_, second_, out_;  // [1 + dims]: the component's, then each dimension's
};
// A stream's switches of mixture component, faded in: when the drawn
// component changes, what the old one would have drawn minus what the new one
// drew (the same frame's output, the same numbers: its mean and its width)
// joins a carry that is added to every draw and decays by exp(-1/N) a frame.
// So the draw leaves the old component over about N frames, and a one-frame
// flicker to another component and back moves it (1 - exp(-1/N)) of the jump. The
// draws then lag the MDN's distribution for those frames. Allocates only when
// constructed.
class ComponentBlend {
 public:
  ComponentBlend(int dims, double frames);
  // Component k was drawn from z into `out` [dims] with `normals`: update the carry and add it.
  template <typename T>
  void apply(const HeadShape& head, const T* z, const SamplingControls& controls, const double* normals, int k,
             T* out);
  int component() const { return last_; }  // the latest frame's, -1 before the first

 private:
  double decay_;
  int last_ = -1;
  std::vector<double> carry_;  // [dims]
};

// Draws as above, with the numbers of `noise` instead of fresh ones, and
// component switches faded in by `blend` when given.
template <typename T>
void sample_frame(const HeadShape& head, const T* z, const SamplingControls& controls, const SamplingNoise& noise,
                  T* out, ComponentBlend* blend = nullptr);

}  // namespace chor::nn
