// Is the dancer on the ground (issue 30)? Generated dance floated: its feet
// seldom came down to the lowest level they reach, its body stood higher and
// its legs straighter than real dance's. Per clip, the floor is the 5th
// percentile of the lowest foot joint's height (foot_joints: "foot", "toe",
// "ankle" in the name) over the clip's frames: each clip stands on its own
// floor, so a clip's feet are held to where they themselves come down.
// (metrics.hpp's FootContact is another floor: each foot joint's own, from
// the training frames, for foot skating.) Pure functions; no I/O.
#pragma once
#include <cstddef>
#include <limits>
#include <nlohmann/json.hpp>

#include "eval/metrics.hpp"

namespace chor::eval {

// A foot joint this close above the clip's floor (or below it) is on it.
constexpr double kGroundMargin = 0.03;  // metres

struct Grounding {
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  std::size_t frames = 0;
  double on_floor_fraction = kNaN;  // frames with a foot joint within kGroundMargin of the floor
  double root_height_m = kNaN;      // the median over frames of the root's height above the floor
  // The median over frames and legs of the knee's angle, hip-knee-ankle, in
  // degrees: 180 is a straight leg. Each leg is an ankle (a foot joint whose
  // parent is not one), its parent (the knee) and grandparent (the hip), as
  // motion/foot_plant.hpp's legs are. NaN on a skeleton without legs.
  double knee_angle_deg = kNaN;
};
// Over every frame of the clips (frames pooled). NaN figures without frames or
// foot joints (the lowest joint stands in for the feet on a skeleton without any).
Grounding grounding(const ClipSet& clips, double margin_m = kGroundMargin);

// {"frames", "on_floor_fraction", "root_height_m", "knee_angle_deg", "margin_m"}; NaN as null.
nlohmann::json to_json(const Grounding& g);

}  // namespace chor::eval
