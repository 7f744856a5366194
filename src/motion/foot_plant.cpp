#include "motion/foot_plant.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <stdexcept>
#include <string>

#include "motion/limb_reach.hpp"

namespace chor {

std::vector<int> foot_joints(const Skeleton& skeleton) {
  std::vector<int> feet;
  for (std::size_t j = 0; j < skeleton.size(); ++j) {
    std::string name = skeleton.names[j];
    std::transform(name.begin(), name.end(), name.begin(), [](unsigned char ch) { return std::tolower(ch); });
    for (const char* part : {"foot", "toe", "ankle"})
      if (name.find(part) != std::string::npos) {
        feet.push_back(static_cast<int>(j));
        break;
      }
  }
  return feet;
}

std::vector<int> foot_joints_or_all(const Skeleton& skeleton) {
  std::vector<int> feet = foot_joints(skeleton);
  if (feet.empty())
    for (std::size_t j = 0; j < skeleton.size(); ++j) feet.push_back(static_cast<int>(j));
  return feet;
}

namespace {

bool descends_from(const Skeleton& s, int j, int ancestor) {
  for (int p = s.parents[j]; p >= 0; p = s.parents[p])
    if (p == ancestor) return true;
  return false;
}

}  // namespace

FootPlant::FootPlant(const Clip& reference, std::size_t window, double margin_m, bool lift)
    : feet_(foot_joints(reference.skeleton)), joints_(reference.joints()), margin_(margin_m), lifts_(lift),
      floor_(feet_.size(), 0.0), ground_(feet_.size(), 0.0), window_(window), heights_(window * feet_.size()),
      scratch_(window) {
  if (reference.frames() == 0 || window == 0)
    throw std::invalid_argument("FootPlant: needs a reference clip with frames and a window of one frame or more");
  const Skeleton& s = reference.skeleton;
  for (std::size_t i = 0; i < feet_.size(); ++i) {
    const int ankle = feet_[i], knee = s.parents[ankle];
    if (knee < 0 || s.parents[knee] < 0 || std::find(feet_.begin(), feet_.end(), knee) != feet_.end()) continue;
    Leg leg{s.parents[knee], knee, {i}, {}};
    for (std::size_t k = 0; k < feet_.size(); ++k)
      if (descends_from(s, feet_[k], ankle)) leg.feet.push_back(k), leg.below.push_back(feet_[k]);
    legs_.push_back(std::move(leg));
  }
  const std::size_t first = reference.frames() > window ? reference.frames() - window : 0;
  for (std::size_t t = first; t < reference.frames(); ++t) remember(reference.frame(t));
  ground_ = floor_;
}

// The frame's foot heights into the window, and each joint's floor from it (nearest rank).
void FootPlant::remember(const float* frame) {
  for (std::size_t i = 0; i < feet_.size(); ++i) heights_[next_ * feet_.size() + i] = frame[3 * feet_[i] + 1];
  next_ = (next_ + 1) % window_;
  filled_ = std::min(filled_ + 1, window_);
  const auto k = static_cast<std::ptrdiff_t>(0.05 * static_cast<double>(filled_ - 1));
  for (std::size_t i = 0; i < feet_.size(); ++i) {
    for (std::size_t t = 0; t < filled_; ++t) scratch_[t] = heights_[t * feet_.size() + i];
    std::nth_element(scratch_.begin(), scratch_.begin() + k, scratch_.begin() + static_cast<std::ptrdiff_t>(filled_));
    floor_[i] = scratch_[static_cast<std::size_t>(k)];
  }
}

bool FootPlant::on_floor(std::size_t i, const float* frame) const {
  return frame[3 * feet_[i] + 1] <= ground_[i] + margin_;
}

// The body rises until none of its feet's floors is under the ground, for a
// floor holds from below (or falls until one stands on it), eased: a
// percentile moves in steps of millimetres, and a step of the whole body each
// frame is jerk. Rising by the mean left the joints a pose tips down (a toe
// pointing) 3-6 cm under the ground, where their low swings read as planted feet sliding.
void FootPlant::keep_on_ground(float* frame) {
  if (feet_.empty()) return;
  double sunk = ground_[0] - floor_[0];
  for (std::size_t i = 1; i < feet_.size(); ++i) sunk = std::max(sunk, ground_[i] - floor_[i]);
  lift_ += kLiftEasing * (sunk - lift_);
  for (std::size_t j = 0; j < joints_; ++j) frame[3 * j + 1] += static_cast<float>(lift_);
}

bool FootPlant::plant(const float* previous, float* frame) {
  remember(frame);
  if (lifts_) keep_on_ground(frame);
  bool any = false;
  for (const Leg& leg : legs_) {
    double dx = 0, dz = 0;
    int planted = 0;
    for (std::size_t i : leg.feet) {
      if (!on_floor(i, previous) || !on_floor(i, frame)) continue;
      dx += frame[3 * feet_[i]] - previous[3 * feet_[i]];
      dz += frame[3 * feet_[i] + 2] - previous[3 * feet_[i] + 2];
      ++planted;
    }
    if (planted == 0) continue;
    any = true;
    reach(leg, dx / planted, dz / planted, frame);
  }
  return any;
}

// Moves the leg's foot back by (dx, dz) and swings its knee to join it to the
// hip with the thigh and shin as long as they were; a foot too far from the hip
// for them comes as near as they reach.
void FootPlant::reach(const Leg& leg, double dx, double dz, float* frame) const {
  const int ankle = feet_[leg.feet[0]];
  const double target[3] = {frame[3 * ankle] - dx, frame[3 * ankle + 1], frame[3 * ankle + 2] - dz};
  reach_two_bone(frame, leg.hip, leg.knee, ankle, leg.below, target);
}

}  // namespace chor
