#include "motion/skeleton.hpp"

#include <algorithm>
#include <stdexcept>

namespace chor {

std::optional<std::size_t> Skeleton::find(std::string_view name) const {
  for (std::size_t j = 0; j < names.size(); ++j)
    if (names[j] == name) return j;
  return std::nullopt;
}

std::size_t Skeleton::dancers() const {
  return static_cast<std::size_t>(std::count(parents.begin(), parents.end(), -1));
}

std::vector<std::pair<int, int>> Skeleton::bones() const {
  std::vector<std::pair<int, int>> out;
  for (std::size_t j = 0; j < parents.size(); ++j)
    if (parents[j] >= 0) out.emplace_back(parents[j], static_cast<int>(j));
  return out;
}

void Skeleton::validate() const {
  if (names.empty()) throw std::logic_error("skeleton has no joints");
  if (parents.size() != names.size()) throw std::logic_error("skeleton: parents and names differ in size");
  if (!rest_offsets.empty() && rest_offsets.size() != names.size())
    throw std::logic_error("skeleton: rest offsets and names differ in size");
  int roots = 0;
  for (std::size_t j = 0; j < parents.size(); ++j) {
    if (parents[j] == -1) ++roots;
    else if (parents[j] < 0 || parents[j] >= static_cast<int>(size()) || parents[j] == static_cast<int>(j))
      throw std::logic_error("skeleton: parent index out of range");
    // Walking up from any joint must reach a root within size() steps.
    int up = static_cast<int>(j);
    for (std::size_t steps = 0; up != -1; ++steps) {
      if (steps > size()) throw std::logic_error("skeleton: parents form a cycle");
      up = parents[up];
    }
  }
  if (roots < 1) throw std::logic_error("skeleton: has no root");
  if (roots > 2) throw std::logic_error("skeleton: more than two roots (one a dancer, a couple at most)");
}

int joint_depth(const Skeleton& s, std::size_t j) {
  int d = 0;
  for (int p = s.parents[j]; p >= 0; p = s.parents[p]) ++d;
  return d;
}

bool descends(const Skeleton& s, std::size_t child, std::size_t ancestor) {
  for (int p = s.parents[child]; p >= 0; p = s.parents[p])
    if (static_cast<std::size_t>(p) == ancestor) return true;
  return false;
}

std::size_t common_ancestor(const Skeleton& s, std::size_t a, std::size_t b) {
  std::size_t m = a;
  while (m != b && !descends(s, b, m) && s.parents[m] >= 0) m = static_cast<std::size_t>(s.parents[m]);
  return m;
}

std::size_t kinect25_joint(std::string_view name) { return *kinect25_skeleton().find(name); }

const Skeleton& kinect25_skeleton() {
  static const Skeleton s = [] {
    Skeleton k;
    // Kinect SDK JointType order; the parents follow the SDK's bone list.
    k.names = {"SpineBase",     "SpineMid",   "Neck",         "Head",      "ShoulderLeft",
               "ElbowLeft",     "WristLeft",  "HandLeft",     "ShoulderRight", "ElbowRight",
               "WristRight",    "HandRight",  "HipLeft",      "KneeLeft",  "AnkleLeft",
               "FootLeft",      "HipRight",   "KneeRight",    "AnkleRight", "FootRight",
               "SpineShoulder", "HandTipLeft", "ThumbLeft",   "HandTipRight", "ThumbRight"};
    k.parents = {-1, 0, 20, 2, 20, 4, 5, 6, 20, 8, 9, 10, 0, 12, 13, 14, 0, 16, 17, 18, 1, 7, 6, 11, 10};
    return k;
  }();
  return s;
}

}  // namespace chor
