// The floor a recording stands on (issue 29). Exporters disagree on where it
// is: Mixamo's hips are at their height in the root's channels, Reallusion's
// only in its OFFSET, a Kinect's floor is a metre and more below its camera.
// So the floor is found from the dancer's feet, and every recording chor
// reads (motion/import.hpp's read_motion_file) is moved up or down onto y = 0,
// unless the user keeps the file's heights (--keep-height).
#pragma once
#include <optional>
#include <vector>

#include "motion/clip.hpp"

namespace chor {

// Which share of the frames have their lowest foot under the floor: the 5th
// percentile, so a few frames of a foot through the ground (noise, a marker
// swap) do not sink the dancer, and a take of jumps still lands on it.
constexpr double kFloorPercentile = 0.05;
// Moves smaller than this are not worth a line in chor import's table.
constexpr double kFloorReportM = 0.02;

// The floor's height under one or more dancers of one take (a couple: both,
// frame t of each at one time): in each frame the lowest of their foot joints
// (foot_plant.hpp's foot_joints; a joint a Kinect did not track in that frame
// left out), the kFloorPercentile-th percentile of that over the frames.
// None when no frame has a foot joint.
std::optional<double> floor_height(const std::vector<const Clip*>& dancers);
// What it takes the percentile of: per frame (the longest dancer's), the
// lowest of the dancers' foot joints; infinity in a frame with none. With
// `or_all`, a skeleton naming no feet gives all its joints (foot_joints_or_all:
// eval's grounding reads it so).
std::vector<double> lowest_foot_heights(const std::vector<const Clip*>& dancers, bool or_all = false);
inline std::optional<double> floor_height(const Clip& clip) { return floor_height(std::vector<const Clip*>{&clip}); }

// Every joint's height + dy, from frame `first` on.
void raise(Clip& clip, double dy, std::size_t first = 0);

// The dancers moved by one amount so that their floor is at y = 0, the move
// recorded in each one's source.floor_shift_m; with no foot joints they stay
// where they are (floor_shift_m stays empty). Returns the move.
std::optional<double> stand_on_floor(const std::vector<Clip*>& dancers);
inline std::optional<double> stand_on_floor(Clip& clip) { return stand_on_floor(std::vector<Clip*>{&clip}); }

}  // namespace chor
