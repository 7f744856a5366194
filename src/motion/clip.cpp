#include "motion/clip.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace chor {

void Clip::validate() const {
  skeleton.validate();
  if (positions.size() % (joints() * 3) != 0) throw std::logic_error("clip: positions are not frames x joints x 3");
  if (!confidence.empty() && confidence.size() != frames() * joints())
    throw std::logic_error("clip: confidence is not frames x joints");
  if (!(fps > 0)) throw std::logic_error("clip: frame rate must be positive");
}

BoundingBox bounding_box(const Clip& clip) {
  BoundingBox box;
  if (clip.positions.empty()) return box;
  constexpr double inf = std::numeric_limits<double>::infinity();
  box.min = {inf, inf, inf};
  box.max = {-inf, -inf, -inf};
  for (std::size_t i = 0; i < clip.positions.size(); ++i) {
    const std::size_t axis = i % 3;
    box.min[axis] = std::min<double>(box.min[axis], clip.positions[i]);
    box.max[axis] = std::max<double>(box.max[axis], clip.positions[i]);
  }
  return box;
}

double point_distance(const float* a, const float* b) {
  double sum = 0;
  for (int k = 0; k < 3; ++k) {
    const double d = static_cast<double>(a[k]) - b[k];
    sum += d * d;
  }
  return std::sqrt(sum);
}

double joint_distance(const Clip& clip, std::size_t t, int a, int b) {
  const float* f = clip.frame(t);
  return point_distance(f + a * 3, f + b * 3);
}

Clip slice_frames(const Clip& clip, std::size_t begin, std::size_t end) {
  if (begin > end || end > clip.frames()) throw std::out_of_range("slice_frames: range outside the clip");
  Clip out;
  out.name = clip.name;
  out.skeleton = clip.skeleton;
  out.fps = clip.fps;
  out.source = clip.source;
  const std::size_t per_frame = clip.joints() * 3;
  out.positions.assign(clip.positions.begin() + begin * per_frame, clip.positions.begin() + end * per_frame);
  if (!clip.confidence.empty())
    out.confidence.assign(clip.confidence.begin() + begin * clip.joints(), clip.confidence.begin() + end * clip.joints());
  return out;
}

}  // namespace chor
