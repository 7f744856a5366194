// Changing a clip's frame rate without aliasing: a Blackman-windowed sinc
// low-pass, evaluated at the new frame times. Its half-amplitude point is 0.9 x
// the lower of the two Nyquist rates; it is flat to ~0.73 x and passes ~1e-4
// from ~1.07 x (60 -> 30 fps: flat to 11 Hz, half at 13.5 Hz, gone by 16 Hz).
// The kernel reaches 17.8 / (the lower rate) seconds each way, 0.6 s at 30 fps;
// that near a clip's ends the weights are renormalised over the frames there
// are, which keeps constants exact but filters less sharply.
#pragma once
#include <cstddef>
#include <vector>

#include "motion/clip.hpp"

namespace chor {

// `x` is frames_in x channels (row-major) sampled at fps_in; returns
// resampled_frame_count(...) x channels at fps_out, frame k at time k / fps_out.
// Channels are filtered independently. Throws ParameterError unless both rates
// are positive and finite.
std::vector<float> resample_signal(const float* x, std::size_t frames_in, std::size_t channels, double fps_in,
                                   double fps_out);

// Number of frames a clip of `frames_in` at fps_in has at fps_out (same duration, first frame kept).
std::size_t resampled_frame_count(std::size_t frames_in, double fps_in, double fps_out);

// Resamples positions, and confidence per joint as the least confident input
// frame within half an output period (at least the nearest frame). Name,
// skeleton and source are kept. A clip already at fps_out is returned unchanged.
// Throws ParameterError for a bad fps_out or clip.fps.
Clip resample(const Clip& clip, double fps_out);

}  // namespace chor
