// Planted feet: a foot that stays on the floor from one frame to the next
// does not slide under the body. Generated frames (generate --plant-feet)
// keep the foot joints that were on the floor in the frame before and are
// on it still where they stood, and bend the leg to reach them: two-bone
// inverse kinematics from the hip, the knee swung in the plane it was in,
// so every bone keeps its length. A foot out of the leg's reach slides only
// as far as it must. Issue 16's partners slid their planted feet in over half
// their frames: their pelvis swayed while the pose did not carry their feet
// against it, which real dancers' bodies do. And the body stays on the
// ground its start stood on: generated followers sank 3-5 cm into it within
// seconds, so their swinging feet skimmed the real floor.
#pragma once
#include <vector>

#include "motion/clip.hpp"

namespace chor {

// Joints whose names hold "foot", "toe" or "ankle" (any case): FootLeft,
// FootRight, AnkleLeft, AnkleRight on Kinect25; lFoot, rFoot and their End
// Sites on the CMU skeleton.
std::vector<int> foot_joints(const Skeleton& skeleton);
// foot_joints, or every joint of a skeleton that names no feet: where a body
// comes down to the floor, for eval's measures of it (classifier, grounding).
std::vector<int> foot_joints_or_all(const Skeleton& skeleton);

// One dancer's feet through a stream of frames (one FootPlant per stream).
class FootPlant {
 public:
  // The ground is each foot joint's 5th percentile height over `reference`'s
  // latest `window` frames (the prime a generation starts from): each dancer
  // stands on its own (a follower in heels on higher ankles than its leader).
  // A foot joint is on the floor within `margin_m` of it: 5 cm, for a short
  // prime's lowest heights lie 1-2 cm under its dancer's floor over a whole
  // take, and at 4 cm feet that real dance would have on the floor were left
  // free to slide (the shipped duet model's skating: 9.1-11.4 % -> 3.2-3.9 %).
  // Each leg is a foot's top joint (the ankle: a foot joint whose parent is
  // none), its parent (the knee) and grandparent (the hip).
  // std::invalid_argument for a reference without frames or a window of none.
  // `lift`: the body is kept on the ground (below); false leaves its height as it comes (a grounded
  // model's frames, whose lowest foot is sampled on the floor).
  FootPlant(const Clip& reference, std::size_t window = 150, double margin_m = kFloorMargin, bool lift = true);
  static constexpr double kFloorMargin = 0.05;

  // The frame [joints * 3] joins the window, which gives the body's own floor
  // (at first the reference's), and the whole frame moves up until no foot
  // joint's floor is under its ground, or down until one's is on it. Then its
  // planted feet are held where they stood in `previous` (see above); every
  // other joint stays as it is. Returns whether any foot joint was on the
  // floor through the step. Allocates nothing.
  bool plant(const float* previous, float* frame);

  const std::vector<int>& joints() const { return feet_; }
  // Each foot joint's floor under the latest frames as they came, and under the reference: the ground.
  const std::vector<double>& floor_m() const { return floor_; }
  const std::vector<double>& ground_m() const { return ground_; }
  // How far plant raised the latest frame onto the ground (negative: lowered).
  double lift_m() const { return lift_; }
  // The share of the way the lift goes each frame to where the floor puts it (a time constant of 20 frames).
  static constexpr double kLiftEasing = 0.05;

 private:
  struct Leg {
    int hip, knee;
    std::vector<std::size_t> feet;  // indices into feet_: the ankle first, then the joints below it
    std::vector<int> below;         // those below it, as joints
  };
  bool on_floor(std::size_t i, const float* frame) const;
  void reach(const Leg& leg, double dx, double dz, float* frame) const;
  void remember(const float* frame);
  void keep_on_ground(float* frame);

  std::vector<int> feet_;
  std::size_t joints_;
  std::vector<Leg> legs_;
  double margin_;
  bool lifts_;
  std::vector<double> floor_;   // each foot joint's floor under the body's latest frames, as they came
  std::vector<double> ground_;  // and under the reference's: where the feet stand
  double lift_ = 0;             // how far the latest frame was raised onto the ground
  std::size_t window_, filled_ = 0, next_ = 0;
  std::vector<float> heights_;  // [window, feet] the latest frames' foot heights, a ring
  std::vector<float> scratch_;  // [window] one joint's, for its percentile
};

}  // namespace chor
