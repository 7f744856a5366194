// Measures of two dancers together (issue 16's duet figures): how far apart
// they stay over the floor, whether they travel together, whether their
// bodies pass through each other, and how near their closest joints come
// (hand holds). Pure functions on two clips of one couple, on Kinect25, one
// rate, one world frame; no I/O.
#pragma once
#include <string>

#include "motion/clip.hpp"

namespace chor::eval {

struct CoupleStats {
  std::size_t frames = 0;  // the frames both clips have
  // The distance between the two roots over the floor (x, z), metres.
  double root_distance_median = 0, root_distance_p5 = 0, root_distance_p95 = 0;
  // Pearson correlation of the roots' floor speeds (each the travel over
  // kTravelSeconds): 1 when they move and pause as one, near 0 when each goes
  // its own way. Speeds, not velocities: a couple turning about each other
  // moves in opposite directions at once (salsa 01+16's velocities: -0.13).
  double velocity_coupling = 0;
  // Share of frames where the bodies interpenetrate: the roots closer than
  // kRootsTooClose, or a limb joint of one inside the other's torso.
  double interpenetration = 0;
  // The closest distance between any joint of one and any of the other, per
  // frame: its median and 5th percentile, metres.
  double closest_joint_median = 0, closest_joint_p5 = 0;
  // Do their hands meet (issue 30)? Per frame, the closest distance between
  // a hand joint of one (kHandJoints: wrist, hand, hand tip, thumb) and one
  // of the other's: its median and 5th percentile, metres, and the share of
  // frames it is under kHandsMeet.
  double hands_median = 0, hands_p5 = 0, hands_meet_fraction = 0;
};

// The hand joints of Kinect25 whose distance says whether a couple holds hands.
constexpr const char* kHandJoints[] = {"WristLeft",  "HandLeft",  "HandTipLeft",  "ThumbLeft",
                                       "WristRight", "HandRight", "HandTipRight", "ThumbRight"};
constexpr double kHandsMeet = 0.10;  // metres

constexpr double kRootsTooClose = 0.15;  // metres
constexpr double kTravelSeconds = 0.5;
// The torso as a capsule from SpineBase to SpineShoulder of this radius.
constexpr double kTorsoRadius = 0.12;  // metres

// Over the frames both clips have. Throws InputError naming `what` when the
// clips are not both on Kinect25, differ in rate, or share fewer than 3 frames.
CoupleStats couple_stats(const Clip& a, const Clip& b, const std::string& what);

}  // namespace chor::eval
