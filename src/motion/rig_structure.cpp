#include "motion/rig_structure.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace chor {

namespace {

double dist(Point3 a, Point3 b) { return (a - b).norm(); }
double horizontal(Point3 a, Point3 b) { return std::hypot(a.x - b.x, a.z - b.z); }

struct Tree {
  const Skeleton& s;
  std::vector<Point3> rest;
  std::vector<std::vector<std::size_t>> children;

  explicit Tree(const Skeleton& skeleton) : s(skeleton), rest(rest_positions(skeleton)), children(skeleton.size()) {
    for (std::size_t j = 0; j < s.size(); ++j)
      if (s.parents[j] >= 0) children[static_cast<std::size_t>(s.parents[j])].push_back(j);
  }
  double y(std::size_t j) const { return rest[j].y; }
  bool descends(std::size_t child, std::size_t ancestor) const { return chor::descends(s, child, ancestor); }
  bool at_or_below(std::size_t j, std::size_t ancestor) const { return j == ancestor || descends(j, ancestor); }
  std::size_t meet(std::size_t a, std::size_t b) const { return common_ancestor(s, a, b); }
  // The joints from below `top` down to `bottom`, top first.
  std::vector<std::size_t> path(std::size_t top, std::size_t bottom) const {
    std::vector<std::size_t> out;
    for (std::size_t j = bottom; j != top && s.parents[j] >= 0; j = static_cast<std::size_t>(s.parents[j]))
      out.push_back(j);
    std::reverse(out.begin(), out.end());
    return out;
  }
  std::vector<std::size_t> leaves() const {
    std::vector<std::size_t> out;
    for (std::size_t j = 0; j < s.size(); ++j)
      if (children[j].empty()) out.push_back(j);
    return out;
  }
};

struct Leg {
  std::size_t hip, knee, ankle;
  std::optional<std::size_t> toe;
};

struct Arm {
  std::optional<std::size_t> clavicle;
  std::size_t shoulder, elbow, wrist;
  std::optional<std::size_t> palm, tip, thumb;
};

struct StructureReader {
  const Tree& t;
  RigReading out;
  double height = 0;  // of the rest pose, from the lowest leaf to the highest

  void problem(std::string text) { out.problems.push_back(std::move(text)); }
  void place(std::string_view target, JointBlend blend, std::string rule) {
    out.placed[kinect25_joint(target)] = Placement{std::move(blend), "structure: " + std::move(rule), true, kStructure};
  }
  void place(std::string_view target, std::size_t j, std::string rule) { place(target, {{j, 1.0}}, std::move(rule)); }
  std::string named(std::size_t j) const { return fmt::format("'{}'", t.s.names[j]); }

  // Down a leg from the pelvis: the ankle ends its last downward segment, the hip starts its first long one,
  // the knee is the joint halfway down between them.
  std::optional<Leg> leg(std::size_t hub, std::size_t foot_leaf) {
    const std::vector<std::size_t> c = t.path(hub, foot_leaf);
    auto from = [&](std::size_t i) { return i == 0 ? t.rest[hub] : t.rest[c[i - 1]]; };
    auto downward = [&](std::size_t i) {
      return from(i).y - t.rest[c[i]].y > horizontal(from(i), t.rest[c[i]]);
    };
    std::optional<std::size_t> ankle, hip;
    for (std::size_t i = 0; i < c.size(); ++i)
      if (downward(i)) ankle = i;
    for (std::size_t i = 0; ankle && i < *ankle && !hip; ++i)
      if (downward(i + 1) && dist(t.rest[c[i]], t.rest[c[i + 1]]) > 0.1 * height) hip = i;
    if (!ankle || !hip || *ankle < *hip + 2) {
      problem(fmt::format("the leg down to {} has no hip, knee and ankle joints one below another", named(foot_leaf)));
      return std::nullopt;
    }
    const double middle = 0.5 * (t.y(c[*hip]) + t.y(c[*ankle]));
    std::size_t knee = *hip + 1;
    for (std::size_t i = *hip + 1; i < *ankle; ++i)
      if (std::abs(t.y(c[i]) - middle) < std::abs(t.y(c[knee]) - middle)) knee = i;
    return Leg{c[*hip], c[knee], c[*ankle], *ankle + 1 < c.size() ? std::optional(c[*ankle + 1]) : std::nullopt};
  }

  // Out along an arm from the spine: the wrist is where the fingers part (or the chain's end), and the
  // shoulder and elbow are the pair that splits the rest as an upper arm and forearm do (about 1.08 to 1).
  std::optional<Arm> arm(std::size_t branch, std::size_t hand_leaf, Point3 forward) {
    const std::vector<std::size_t> c = t.path(branch, hand_leaf);
    std::vector<double> d(c.size(), 0);
    for (std::size_t i = 1; i < c.size(); ++i) d[i] = d[i - 1] + dist(t.rest[c[i - 1]], t.rest[c[i]]);
    const std::size_t last = c.size() - 1;
    std::optional<std::size_t> wrist;
    for (std::size_t i = 0; i < last; ++i)
      if (t.children[c[i]].size() >= 2 && d[last] - d[i] < 0.15 * height) wrist = i;
    if (!wrist) {  // no fingers part: the wrist ends the last long segment (fingers' are short), an end site aside
      std::size_t end = t.s.names[c[last]].ends_with("_End") && last > 0 ? last - 1 : last;
      wrist = end;
      while (*wrist > 0 && d[*wrist] - d[*wrist - 1] < 0.07 * height) --*wrist;
    }
    double best = 1e300;
    std::optional<std::pair<std::size_t, std::size_t>> pair;
    for (std::size_t s = 0; s + 2 <= *wrist; ++s)
      for (std::size_t e = s + 1; e < *wrist; ++e) {
        const double score = std::abs((d[e] - d[s]) / std::max(d[*wrist] - d[e], 1e-9) - 1.08);
        if (score < best) best = score, pair = std::pair(s, e);
      }
    if (!pair) {
      problem(fmt::format("the arm out to {} has no shoulder, elbow and wrist joints one after another",
                          named(hand_leaf)));
      return std::nullopt;
    }
    Arm a{pair->first > 0 ? std::optional(c[pair->first - 1]) : std::nullopt, c[pair->first], c[pair->second],
          c[*wrist], std::nullopt, std::nullopt, std::nullopt};
    if (*wrist + 1 < last) a.palm = c[*wrist + 1];
    if (*wrist < last) a.tip = c[last];
    double most = -1e300;  // the thumb: the finger that points most forward
    for (std::size_t j = 0; j < t.s.size(); ++j)
      if (t.children[j].empty() && t.descends(j, a.wrist) && !t.at_or_below(hand_leaf, j) && j != hand_leaf) {
        const double ahead = (t.rest[j] - t.rest[a.wrist]).dot(forward);
        if (ahead > most) most = ahead, a.thumb = j;
      }
    return a;
  }

  void place_leg(const Leg& l, const std::string& side) {
    place("Hip" + side, l.hip, "the leg's first long drop");
    place("Knee" + side, l.knee, "halfway down the leg");
    place("Ankle" + side, l.ankle, "where the leg turns forward");
    if (l.toe) place("Foot" + side, *l.toe, "the toe");
  }

  void place_arm(const Arm& a, const std::string& side) {
    place("Shoulder" + side, a.shoulder, "the arm's start, by its segments' lengths");
    place("Elbow" + side, a.elbow, "between the upper arm and forearm, by their lengths");
    place("Wrist" + side, a.wrist, "where the fingers part");
    if (a.palm) place("Hand" + side, *a.palm, "the longest finger's base");
    if (a.tip) place("HandTip" + side, *a.tip, "the longest finger's tip");
    if (a.thumb) place("Thumb" + side, *a.thumb, "the finger pointing most forward");
  }

  void read();
  void spine(std::size_t hub, std::size_t head_leaf, const Arm& left, const Arm& right);
};

void StructureReader::read() {
  const std::vector<std::size_t> leaves = t.leaves();
  if (leaves.size() < 5)
    return problem(fmt::format("its tree has {} ends; a body has five (feet, hands, head)", leaves.size()));
  auto by_y = [&](std::size_t a, std::size_t b) { return t.y(a) < t.y(b); };
  const std::size_t low = *std::min_element(leaves.begin(), leaves.end(), by_y);
  const std::size_t head_leaf = *std::max_element(leaves.begin(), leaves.end(), by_y);
  height = t.y(head_leaf) - t.y(low);
  if (!(height > 0)) return problem("its rest pose has no height");
  std::optional<std::size_t> other;  // the other foot: the lowest end whose branch parts from this one high up
  for (std::size_t j : leaves)
    if (t.y(t.meet(low, j)) - t.y(low) > 0.3 * height && (!other || t.y(j) < t.y(*other))) other = j;
  if (!other) return problem("no two ends part high enough to be legs");
  const std::size_t hub = t.meet(low, *other);
  const auto a = leg(hub, low), b = leg(hub, *other);
  if (!a || !b) return;
  if (!a->toe || !b->toe) return problem("its feet have no toe joints, so which way it faces (and its left) is unknown");
  Point3 forward = t.rest[*a->toe] - t.rest[a->ankle] + t.rest[*b->toe] - t.rest[b->ankle];
  forward.y = 0;  // level
  const Point3 left = Point3{0, 1, 0}.cross(forward);
  auto lateral = [&](std::size_t j) { return (t.rest[j] - t.rest[hub]).dot(left) / std::max(left.norm(), 1e-12); };
  if ((lateral(a->hip) > 0) == (lateral(b->hip) > 0)) return problem("both legs lie on one side of the body");
  const Leg& leg_left = lateral(a->hip) > 0 ? *a : *b;
  const Leg& leg_right = lateral(a->hip) > 0 ? *b : *a;
  const std::size_t leg_tops[2] = {t.path(hub, low).front(), t.path(hub, *other).front()};
  std::optional<Arm> arms[2];
  for (int side = 0; side < 2; ++side) {
    std::optional<std::size_t> reach;  // the end farthest to this side, off the legs
    for (std::size_t j : leaves) {
      const double out = side == 0 ? lateral(j) : -lateral(j);
      if (t.at_or_below(j, leg_tops[0]) || t.at_or_below(j, leg_tops[1]) || j == head_leaf || out < 0.15 * height)
        continue;
      if (!reach || out > (side == 0 ? lateral(*reach) : -lateral(*reach))) reach = j;
    }
    if (!reach)
      return problem(fmt::format("no end reaches out to the body's {} as an arm", side == 0 ? "left" : "right"));
    arms[side] = arm(t.meet(*reach, head_leaf), *reach, forward);
    if (!arms[side]) return;
  }
  place_leg(leg_left, "Left");
  place_leg(leg_right, "Right");
  place_arm(*arms[0], "Left");
  place_arm(*arms[1], "Right");
  spine(hub, head_leaf, *arms[0], *arms[1]);
}

// The pelvis where the legs meet, the neck above where the arms part, the head at the top; SpineMid the
// spine joint halfway up, SpineShoulder between the clavicles.
void StructureReader::spine(std::size_t hub, std::size_t head_leaf, const Arm& left, const Arm& right) {
  place("SpineBase", hub, "where the legs meet");
  const std::size_t arms = t.meet(left.shoulder, right.shoulder);
  const std::vector<std::size_t> up = t.path(t.meet(hub, head_leaf), head_leaf);
  const auto at_arms = std::find(up.begin(), up.end(), arms);
  if (at_arms != up.end() && at_arms + 1 != up.end() && *(at_arms + 1) != head_leaf)
    place("Neck", *(at_arms + 1), "above where the arms part");
  const int up_one = t.s.parents[head_leaf];
  const std::size_t parent = up_one >= 0 ? static_cast<std::size_t>(up_one) : head_leaf;
  if (parent != arms && t.y(head_leaf) <= t.y(parent))  // a face's end (a jaw) below the head's joint
    place("Head", parent, "the joint of the highest end");
  else if (parent != arms && t.y(head_leaf) - t.y(parent) > 0.04 * height)
    place("Head", {{parent, 0.5}, {head_leaf, 0.5}}, "the highest end and its joint");
  else
    place("Head", head_leaf, "the highest end");
  if (left.clavicle && right.clavicle)
    place("SpineShoulder", {{*left.clavicle, 0.5}, {*right.clavicle, 0.5}}, "between the clavicles");
  const double middle = 0.5 * t.y(hub) + 0.25 * (t.y(left.shoulder) + t.y(right.shoulder));
  std::optional<std::size_t> mid;
  for (auto it = up.begin(); it != at_arms && it != up.end(); ++it)
    if (*it != hub && t.y(*it) > t.y(hub) && (!mid || std::abs(t.y(*it) - middle) < std::abs(t.y(*mid) - middle)))
      mid = *it;
  if (mid) place("SpineMid", *mid, "halfway up the spine");
}

}  // namespace

RigReading read_rig_by_structure(const Skeleton& source) {
  const Tree t(source);
  StructureReader r{t, {Placements(kinect25_skeleton().size()), {}}};
  r.read();
  return r.out;
}

}  // namespace chor
