// A clip: one recording of one performer, as 3D joint positions over time.
// Positions are metres, Y up, right-handed, stored frames x joints x 3.
#pragma once
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "motion/skeleton.hpp"

namespace chor {

// Kinect v2 TrackingState, kept per joint and frame where the source has it.
enum class Tracking : std::uint8_t { NotTracked = 0, Inferred = 1, Tracked = 2 };

// Where a clip came from, so that a corpus can say what it was built of.
struct ClipSource {
  std::string path;    // the file it was read from
  std::string format;  // "bvh", "kinect-csv", "npy", "generated" (path: the run)
  double fps = 0;           // the rate it was read at (the file's, or the user's override)
  double declared_fps = 0;  // the rate the file itself states (0 if it states none)
  std::string partner_path{};  // a couple's (couple_import.hpp): dancer B's file; path is A's. Else empty
  // How far it was moved up to stand on the floor as it was read (floor.hpp): none where it was not
  // (--keep-height, a chor clip, a dancer without foot joints).
  std::optional<double> floor_shift_m{};
};

struct Clip {
  std::string name;
  Skeleton skeleton;
  double fps = 30;
  std::vector<float> positions;          // frames * joints * 3
  std::vector<std::uint8_t> confidence;  // frames * joints Tracking values, or empty
  ClipSource source;

  std::size_t joints() const { return skeleton.size(); }
  std::size_t frames() const { return joints() ? positions.size() / (joints() * 3) : 0; }
  double seconds() const { return fps > 0 ? static_cast<double>(frames()) / fps : 0; }
  float* frame(std::size_t t) { return positions.data() + t * joints() * 3; }
  const float* frame(std::size_t t) const { return positions.data() + t * joints() * 3; }
  // Throws std::logic_error if the arrays do not match the skeleton.
  void validate() const;
};

struct BoundingBox {
  Vec3 min{0, 0, 0}, max{0, 0, 0};
};
BoundingBox bounding_box(const Clip& clip);

// Distance between joints a and b in frame t.
double joint_distance(const Clip& clip, std::size_t t, int a, int b);
// The distance between two points given as x, y, z floats, in double.
double point_distance(const float* a, const float* b);

// A copy of frames [begin, end) of `clip`.
Clip slice_frames(const Clip& clip, std::size_t begin, std::size_t end);

}  // namespace chor
