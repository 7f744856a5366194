#include "motion/floor.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "motion/foot_plant.hpp"

namespace chor {

std::vector<double> lowest_foot_heights(const std::vector<const Clip*>& dancers, bool or_all) {
  std::size_t frames = 0;
  std::vector<std::vector<int>> feet;
  for (const Clip* c : dancers) {
    frames = std::max(frames, c->frames());
    feet.push_back(or_all ? foot_joints_or_all(c->skeleton) : foot_joints(c->skeleton));
  }
  std::vector<double> lowest(frames);
  for (std::size_t t = 0; t < frames; ++t) {
    double low = std::numeric_limits<double>::infinity();
    for (std::size_t d = 0; d < dancers.size(); ++d) {
      const Clip& c = *dancers[d];
      if (t >= c.frames()) continue;
      const bool tracking = !c.confidence.empty();
      for (int j : feet[d]) {
        if (tracking && c.confidence[t * c.joints() + j] == static_cast<std::uint8_t>(Tracking::NotTracked)) continue;
        low = std::min(low, static_cast<double>(c.frame(t)[3 * j + 1]));
      }
    }
    lowest[t] = low;
  }
  return lowest;
}

std::optional<double> floor_height(const std::vector<const Clip*>& dancers) {
  std::vector<double> lowest = lowest_foot_heights(dancers);
  std::erase_if(lowest, [](double h) { return std::isinf(h); });  // frames without a foot joint
  if (lowest.empty()) return std::nullopt;
  // The percentile between the two nearest ranks, as eval's percentile.
  std::sort(lowest.begin(), lowest.end());
  const double pos = kFloorPercentile * static_cast<double>(lowest.size() - 1);
  const std::size_t below = static_cast<std::size_t>(pos), above = std::min(below + 1, lowest.size() - 1);
  return lowest[below] + (pos - static_cast<double>(below)) * (lowest[above] - lowest[below]);
}

void raise(Clip& clip, double dy, std::size_t first) {
  const std::size_t values = clip.joints() * 3;
  for (std::size_t i = first * values + 1; i < clip.positions.size(); i += 3)
    clip.positions[i] = static_cast<float>(clip.positions[i] + dy);
}

std::optional<double> stand_on_floor(const std::vector<Clip*>& dancers) {
  const std::optional<double> floor = floor_height(std::vector<const Clip*>(dancers.begin(), dancers.end()));
  if (!floor) return std::nullopt;
  for (Clip* c : dancers) {
    raise(*c, -*floor);
    c->source.floor_shift_m = -*floor;
  }
  return -*floor;
}

}  // namespace chor
