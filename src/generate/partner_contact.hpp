// Partners who touch (issue 30): a generated follower holds its leader's
// hands where they are in reach, and its body keeps out of the leader's.
// Real salsa partners' closest hands are a median 16 cm apart and under
// 10 cm in 38 % of frames; the shipped partner model's stayed 70 cm apart:
// twenty-odd couples teach it where to stand, not where the hands meet.
// So generation takes the contact as plant feet takes the floor's:
//  - held hands: a follower's arm takes the nearest of the leader's hands
//    that its arm nearly reaches (not one the leader holds on its own
//    torso) and bends to it (two-bone inverse kinematics from the shoulder, bones
//    kept), the grip easing in and out over kGripFrames;
//  - the arm's pull: a follower holding a hand beyond kHoldSlack of its
//    arm's length steps toward it, a share of the excess each frame;
//  - room: a leader's limb inside the follower's torso (or the follower's in
//    the leader's, or the roots closer than kRoom) moves the follower out of
//    it. Both moves go into the root's step before the frame is decoded, so
//    planted feet stay planted as the body comes.
// Kinect25 joint names; a skeleton without them holds nothing.
#pragma once
#include <array>
#include <vector>

#include "motion/skeleton.hpp"

namespace chor::generate {

class PartnerContact {
 public:
  explicit PartnerContact(const Skeleton& skeleton);
  static constexpr double kGripFrames = 6;    // a grip takes and lets go over this many frames
  // Of the arm's length (shoulder to wrist, as the frame has it): a hand is
  // taken within kTakeReach, with the wrist's span to it, and let go beyond
  // kKeepReach (a held hand draws the follower in, so it is let go farther).
  static constexpr double kTakeReach = 1.2;
  static constexpr double kKeepReach = 1.4;
  static constexpr double kHoldSlack = 0.9;   // of the arm's length: beyond it a held hand pulls
  static constexpr double kHoldPull = 0.05;   // the share of the excess a frame
  static constexpr double kRoom = 0.15;       // metres from a torso's spine (and between roots) kept clear

  bool usable() const { return usable_; }
  // How far (X, Z) the follower must step this frame, from its latest
  // settled frame (see hold) beside the leader's frame now: out of the
  // leader's body, and toward a hand it holds. Zero before any frame.
  std::array<double, 2> step(const float* leader) const;
  // The follower's settled frame beside the leader's at the same time: its
  // arms bend to the hands they hold, and the frame is kept for step.
  // Returns whether it moved a joint. Allocates nothing.
  bool hold(const float* leader, float* follower);

 private:
  struct Arm {
    int shoulder = -1, elbow = -1, wrist = -1, hand = -1;
    std::vector<int> below;  // joints below the wrist: they move with it
    int held = -1;           // the leader's hand it holds (an index into hands_), or none
    double grip = 0;         // 0-1, eased
  };
  // Whether the arm (`arm_m` long, shoulder to wrist) can take or keep the leader's hand `hand`.
  bool reachable(const Arm& arm, double arm_m, const float* follower, const float* leader, int hand) const;

  bool usable_ = false;
  int root_ = -1, spine_top_ = -1;
  std::array<Arm, 2> arms_;
  std::array<int, 2> hands_{-1, -1};  // the leader's hand joints (left, right)
  std::vector<int> limbs_;            // joints that can pass through a torso
  std::vector<float> last_;           // the follower's latest settled frame
  bool seen_ = false;                 // one is there
};

}  // namespace chor::generate
