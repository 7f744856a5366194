#include "motion/bones.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace chor {

std::vector<double> bone_lengths(const Skeleton& skeleton, const float* frame) {
  std::vector<double> out(skeleton.size(), 0.0);
  for (std::size_t j = 0; j < skeleton.size(); ++j)
    if (skeleton.parents[j] >= 0) out[j] = point_distance(frame + 3 * j, frame + 3 * skeleton.parents[j]);
  return out;
}

std::vector<double> median_bone_lengths(const Clip& clip) {
  const std::size_t joints = clip.skeleton.size(), frames = clip.frames();
  std::vector<double> out(joints, 0.0), lengths(frames);
  for (std::size_t j = 0; j < joints; ++j) {
    const int p = clip.skeleton.parents[j];
    if (p < 0 || frames == 0) continue;
    for (std::size_t f = 0; f < frames; ++f) {
      const float* frame = clip.positions.data() + f * joints * 3;
      lengths[f] = point_distance(frame + 3 * j, frame + 3 * p);
    }
    std::nth_element(lengths.begin(), lengths.begin() + frames / 2, lengths.end());
    out[j] = lengths[frames / 2];
  }
  return out;
}

std::vector<int> parents_first(const Skeleton& skeleton) {
  std::vector<int> order;
  for (std::size_t j = 0; j < skeleton.size(); ++j)
    if (skeleton.parents[j] < 0) order.push_back(static_cast<int>(j));
  for (std::size_t i = 0; i < order.size(); ++i)  // breadth first from the root
    for (std::size_t j = 0; j < skeleton.size(); ++j)
      if (skeleton.parents[j] == order[i]) order.push_back(static_cast<int>(j));
  if (order.size() != skeleton.size()) throw std::logic_error("parents_first: the skeleton is not one tree");
  return order;
}

BoneHolder::BoneHolder(const Skeleton& skeleton, std::vector<double> lengths)
    : parents_(skeleton.parents), order_(parents_first(skeleton)), lengths_(std::move(lengths)),
      original_(3 * skeleton.size()) {
  if (lengths_.size() != skeleton.size()) throw std::invalid_argument("BoneHolder: one length per joint");
}

void BoneHolder::hold(float* frame, const float* previous) const {
  std::copy(frame, frame + original_.size(), original_.begin());
  for (int j : order_) {
    const int p = parents_[j];
    if (p < 0) continue;
    double d[3];
    for (int a = 0; a < 3; ++a) d[a] = original_[3 * j + a] - original_[3 * p + a];
    double n = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    if (n < 1e-9 && previous) {
      for (int a = 0; a < 3; ++a) d[a] = previous[3 * j + a] - previous[3 * p + a];
      n = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    }
    if (n < 1e-9) d[0] = d[2] = 0, d[1] = n = 1;
    for (int a = 0; a < 3; ++a) frame[3 * j + a] = static_cast<float>(frame[3 * p + a] + lengths_[j] * d[a] / n);
  }
}

}  // namespace chor
