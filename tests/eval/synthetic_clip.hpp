// Clips sampled from a pose function of time: the synthetic motion whose
// measures the eval tests know in advance.
#pragma once
#include <cmath>
#include <string>

#include "motion/clip.hpp"

namespace chor::test {

// `seconds` of frames at fps, frame t the joints pose(t / fps) returns (any range of Vec3).
template <typename PoseAt>
Clip sampled_clip(const std::string& name, const Skeleton& skeleton, double fps, double seconds, const PoseAt& pose) {
  Clip c;
  c.name = name;
  c.skeleton = skeleton;
  c.fps = fps;
  const auto frames = static_cast<std::size_t>(std::llround(seconds * fps));
  for (std::size_t t = 0; t < frames; ++t)
    for (const Vec3& j : pose(static_cast<double>(t) / fps))
      for (double v : j) c.positions.push_back(static_cast<float>(v));
  return c;
}

}  // namespace chor::test
