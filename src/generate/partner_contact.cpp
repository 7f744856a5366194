#include "generate/partner_contact.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "motion/limb_reach.hpp"
#include "motion/point.hpp"

namespace chor::generate {

namespace {

using P = Point3;

P at(const float* frame, int j) { return joint_at(frame, j); }

// The point of the segment [a, b] nearest p.
P nearest_on(P p, P a, P b) {
  const P ab = b - a;
  const double len2 = ab.dot(ab);
  const double s = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return a + ab * s;
}

// The push (X, Z) that takes `away` from `from` to `room` metres over the floor, or none where it is that far.
std::array<double, 2> push_apart(P away, P from, double room) {
  const double dx = away.x - from.x, dz = away.z - from.z, d = std::hypot(dx, dz);
  if (!(d < room) || !(d > 1e-9)) return {0, 0};
  return {dx / d * (room - d), dz / d * (room - d)};
}

double arm_length(const float* frame, int shoulder, int elbow, int wrist) {
  return (at(frame, elbow) - at(frame, shoulder)).norm() + (at(frame, wrist) - at(frame, elbow)).norm();
}

// Where the wrist goes for the follower's hand to lie on the leader's.
P wrist_target(const float* follower, int wrist, int hand, P leader_hand) {
  return leader_hand - (at(follower, hand) - at(follower, wrist));
}



}  // namespace

PartnerContact::PartnerContact(const Skeleton& s) {
  const auto find = [&](const std::string& name) { return s.find(name) ? static_cast<int>(*s.find(name)) : -1; };
  root_ = find("SpineBase");
  spine_top_ = find("SpineShoulder");
  usable_ = root_ >= 0 && spine_top_ >= 0;
  const char* sides[2] = {"Left", "Right"};
  for (int k = 0; k < 2; ++k) {
    const std::string side = sides[k];
    Arm& a = arms_[k];
    a.shoulder = find("Shoulder" + side), a.elbow = find("Elbow" + side), a.wrist = find("Wrist" + side);
    a.hand = find("Hand" + side);
    for (const char* part : {"Hand", "HandTip", "Thumb"})
      if (find(part + side) >= 0) a.below.push_back(find(part + side));
    hands_[k] = a.hand;
    usable_ = usable_ && a.shoulder >= 0 && a.elbow >= 0 && a.wrist >= 0 && a.hand >= 0;
    for (const char* part : {"Elbow", "Wrist", "Hand", "Knee", "Ankle", "Foot"})
      if (find(part + side) >= 0) limbs_.push_back(find(part + side));
  }
  last_.assign(s.size() * 3, 0.f);
}

bool PartnerContact::reachable(const Arm& arm, double arm_m, const float* follower, const float* leader, int hand) const {
  const P h = at(leader, hands_[hand]);
  // A hand the leader holds against its own body is not the follower's to take.
  if ((h - nearest_on(h, at(leader, root_), at(leader, spine_top_))).norm() < kRoom) return false;
  const double span = (wrist_target(follower, arm.wrist, arm.hand, h) - at(follower, arm.shoulder)).norm();
  return span < (arm.held == hand ? kKeepReach : kTakeReach) * arm_m;
}

std::array<double, 2> PartnerContact::step(const float* leader) const {
  std::array<double, 2> out{0, 0};
  if (!usable_ || !seen_) return out;
  const float* me = last_.data();
  // Room: the deepest of the follower's overlaps with the leader's body.
  std::array<double, 2> room{0, 0};
  const auto deepest = [&](std::array<double, 2> p) {
    if (std::hypot(p[0], p[1]) > std::hypot(room[0], room[1])) room = p;
  };
  const P my_base = at(me, root_), my_top = at(me, spine_top_), its_base = at(leader, root_), its_top = at(leader, spine_top_);
  for (int j : limbs_) {
    const P theirs = at(leader, j), mine = at(me, j);
    deepest(push_apart(nearest_on(theirs, my_base, my_top), theirs, kRoom));
    deepest(push_apart(mine, nearest_on(mine, its_base, its_top), kRoom));
  }
  deepest(push_apart(my_base, its_base, kRoom));
  out = room;
  // The arms' pull toward the hands they hold.
  for (const Arm& a : arms_) {
    if (a.grip <= 0) continue;
    const P shoulder = at(me, a.shoulder), to = wrist_target(me, a.wrist, a.hand, at(leader, hands_[a.held]));
    const double excess = (to - shoulder).norm() - kHoldSlack * arm_length(me, a.shoulder, a.elbow, a.wrist);
    const double dx = to.x - shoulder.x, dz = to.z - shoulder.z, d = std::hypot(dx, dz);
    if (excess > 0 && d > 1e-9) out[0] += a.grip * kHoldPull * excess * dx / d, out[1] += a.grip * kHoldPull * excess * dz / d;
  }
  return out;
}

bool PartnerContact::hold(const float* leader, float* follower) {
  if (!usable_) return false;
  bool moved = false;
  for (int k = 0; k < 2; ++k) {
    Arm& a = arms_[k];
    const int other = arms_[1 - k].held;
    const double arm_m = arm_length(follower, a.shoulder, a.elbow, a.wrist);
    if (a.held < 0) {  // take the nearest free hand in reach
      double best = INFINITY;
      for (int h = 0; h < 2; ++h) {
        const double d = (at(leader, hands_[h]) - at(follower, a.hand)).norm();
        if (h != other && d < best && reachable(a, arm_m, follower, leader, h)) best = d, a.held = h;
      }
    }
    if (a.held < 0) continue;
    const double toward = reachable(a, arm_m, follower, leader, a.held) ? 1 : -1;
    a.grip = std::clamp(a.grip + toward / kGripFrames, 0.0, 1.0);
    if (a.grip <= 0) {
      a.held = -1;
      continue;
    }
    const double w = a.grip * a.grip * (3 - 2 * a.grip);  // eased in and out
    const P wrist = at(follower, a.wrist), to = wrist_target(follower, a.wrist, a.hand, at(leader, hands_[a.held]));
    const P goal = wrist + (to - wrist) * w;
    const double target[3] = {goal.x, goal.y, goal.z};
    moved = reach_two_bone(follower, a.shoulder, a.elbow, a.wrist, a.below, target) || moved;
  }
  std::copy(follower, follower + last_.size(), last_.begin());
  seen_ = true;
  return moved;
}

}  // namespace chor::generate
