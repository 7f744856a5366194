// What a model frame holds: the joints' world positions, or a pose that
// cannot drift apart from where the dancer is. Root-relative frames keep
// every joint but the root relative to the root; the root's own slot holds
// its horizontal velocity (X and Z, metres per frame) and its height (Y), so
// the floor position is integrated while the pose and height stay bounded.
#pragma once
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "motion/clip.hpp"

namespace chor {

enum class Coordinates { World, RootRelative };
std::string to_string(Coordinates coords);
std::optional<Coordinates> parse_coordinates(std::string_view text);  // "world" or "root-relative"

// The skeleton's root joint.
int root_joint(const Skeleton& skeleton);

// One frame [joints * 3] of positions to model coordinates. `previous_root`
// (3 values) is the root of the frame before, for the root's velocity.
void encode_frame(Coordinates coords, int root, std::size_t joints, const float* positions, const float* previous_root,
                  float* model_frame);
// The inverse: positions from a model frame and the previous frame's root.
void decode_frame(Coordinates coords, int root, std::size_t joints, const float* model_frame,
                  const float* previous_root, float* positions);

// A clip's frames in model coordinates [frames, joints * 3]. The first frame's
// root velocity is the second's (a clip has no frame before it).
std::vector<float> encode_clip(Coordinates coords, const Clip& clip);

}  // namespace chor
