#include "motion/coordinates.hpp"

#include <algorithm>
#include <stdexcept>

namespace chor {

std::string to_string(Coordinates coords) { return coords == Coordinates::World ? "world" : "root-relative"; }

std::optional<Coordinates> parse_coordinates(std::string_view text) {
  if (text == "world") return Coordinates::World;
  if (text == "root-relative") return Coordinates::RootRelative;
  return std::nullopt;
}

int root_joint(const Skeleton& skeleton) {
  for (std::size_t j = 0; j < skeleton.size(); ++j)
    if (skeleton.parents[j] < 0) return static_cast<int>(j);
  throw std::logic_error("root_joint: the skeleton has no root");
}

void encode_frame(Coordinates coords, int root, std::size_t joints, const float* p, const float* previous_root,
                  float* f) {
  if (coords == Coordinates::World) {
    std::copy(p, p + joints * 3, f);
    return;
  }
  const float* r = p + 3 * root;
  for (std::size_t j = 0; j < joints; ++j)
    if (static_cast<int>(j) != root)
      for (int a = 0; a < 3; ++a) f[3 * j + a] = p[3 * j + a] - r[a];
  float* slot = f + 3 * root;
  slot[0] = r[0] - previous_root[0];
  slot[1] = r[1];
  slot[2] = r[2] - previous_root[2];
}

void decode_frame(Coordinates coords, int root, std::size_t joints, const float* f, const float* previous_root,
                  float* p) {
  if (coords == Coordinates::World) {
    std::copy(f, f + joints * 3, p);
    return;
  }
  const float* slot = f + 3 * root;
  const float r[3] = {previous_root[0] + slot[0], slot[1], previous_root[2] + slot[2]};
  for (std::size_t j = 0; j < joints; ++j)
    for (int a = 0; a < 3; ++a) p[3 * j + a] = static_cast<int>(j) == root ? r[a] : r[a] + f[3 * j + a];
}

std::vector<float> encode_clip(Coordinates coords, const Clip& clip) {
  const std::size_t joints = clip.joints(), frames = clip.frames(), values = joints * 3;
  std::vector<float> out(clip.positions.size());
  if (frames == 0) return out;
  const int root = root_joint(clip.skeleton);
  float before[3];
  const float* r0 = clip.frame(0) + 3 * root;
  const float* r1 = clip.frame(frames > 1 ? 1 : 0) + 3 * root;
  for (int a = 0; a < 3; ++a) before[a] = 2 * r0[a] - r1[a];  // frame 0 moves as frame 1 does
  for (std::size_t t = 0; t < frames; ++t) {
    encode_frame(coords, root, joints, clip.frame(t), t == 0 ? before : clip.frame(t - 1) + 3 * root,
                 out.data() + t * values);
  }
  return out;
}

}  // namespace chor
