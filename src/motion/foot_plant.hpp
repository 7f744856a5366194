// Planted feet: a foot that stays on the floor from one frame to the next
// does not slide under the body. Generated frames (generate --plant-feet)
// keep the foot joints that were on the floor in the frame before and are
// on it still where they stood, and bend the leg to reach them: two-bone
// inverse kinematics from the hip, the knee swung in the plane it was in,
// so every bone keeps its length. A foot out of the leg's reach slides only
// as far as it must. Issue 16's partners slid their planted feet in over half
// their frames: their pelvis swayed while the pose did not carry their feet
// against it, which real dancers' bodies do.
#pragma once
#include <vector>

#include "motion/clip.hpp"

namespace chor {

// Joints whose names hold "foot", "toe" or "ankle" (any case): FootLeft,
// FootRight, AnkleLeft, AnkleRight on Kinect25; lFoot, rFoot and their End
// Sites on the CMU skeleton.
std::vector<int> foot_joints(const Skeleton& skeleton);

// One dancer's feet through a stream of frames (one FootPlant per stream).
class FootPlant {
 public:
  // A foot joint is on the floor within `margin_m` of its floor height: its
  // 5th percentile height over the latest `window` frames, at first
  // `reference`'s (the prime a generation starts from), then more and more
  // the frames planted since: each dancer's floor is where its own feet
  // stand (a follower in heels stands on higher ankles than its leader).
  // Each leg is a foot's top joint (the ankle: a foot joint whose parent is
  // none), its parent (the knee) and grandparent (the hip).
  // std::invalid_argument for a reference without frames or a window of none.
  FootPlant(const Clip& reference, std::size_t window = 150, double margin_m = 0.04);

  // Holds `frame`'s [joints * 3] planted feet where they stood in `previous`
  // (see above); heights and every other joint stay as they are. Then the
  // frame joins the window. Returns whether any foot joint was on the floor
  // through the step. Allocates nothing.
  bool plant(const float* previous, float* frame);

  const std::vector<int>& joints() const { return feet_; }
  const std::vector<double>& floor_m() const { return floor_; }

 private:
  struct Leg {
    int hip, knee;
    std::vector<std::size_t> feet;  // indices into feet_: the ankle first, then the joints below it
  };
  bool on_floor(std::size_t i, const float* frame) const;
  void reach(const Leg& leg, double dx, double dz, float* frame) const;
  void remember(const float* frame);

  std::vector<int> feet_;
  std::vector<Leg> legs_;
  double margin_;
  std::vector<double> floor_;
  std::size_t window_, filled_ = 0, next_ = 0;
  std::vector<float> heights_;  // [window, feet] the latest frames' foot heights, a ring
  std::vector<float> scratch_;  // [window] one joint's, for its percentile
};

}  // namespace chor
