// Changing a clip's frame rate without aliasing: a windowed-sinc low-pass at
// the lower of the two Nyquist rates, evaluated at the new frame times.
#pragma once
#include <cstddef>
#include <vector>

#include "motion/clip.hpp"

namespace chor {

// `x` is frames_in x channels (row-major) sampled at fps_in; returns
// frames_out x channels at fps_out, frame k at time k / fps_out.
std::vector<float> resample_signal(const float* x, std::size_t frames_in, std::size_t channels, double fps_in,
                                   double fps_out);

// Number of frames a clip of `frames_in` at fps_in has at fps_out (same duration, first frame kept).
std::size_t resampled_frame_count(std::size_t frames_in, double fps_in, double fps_out);

// Resamples positions (and confidence, by the least confident nearby frame).
// A clip already at fps_out is returned unchanged.
Clip resample(const Clip& clip, double fps_out);

}  // namespace chor
