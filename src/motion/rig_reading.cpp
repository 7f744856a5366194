#include "motion/rig_reading.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "motion/joint_names.hpp"

namespace chor {

namespace {

constexpr double kNamed = 0.9;        // a synonym, its side where the structure says
constexpr double kNamedUnchecked = 0.8;  // a synonym, or a chain's order read for it, no toes to face by
constexpr double kStructure = 0.7;    // where the tree puts it (the pelvis where the legs meet)

struct Rig {
  const Skeleton& s;
  std::vector<JointMeaning> meaning;
  std::vector<int> depth;
  std::vector<Vec3> rest;

  explicit Rig(const Skeleton& skeleton) : s(skeleton), rest(rest_positions(skeleton)) {
    for (std::size_t j = 0; j < s.size(); ++j) {
      meaning.push_back(read_joint_name(s.names[j]));
      int d = 0;
      for (int p = s.parents[j]; p >= 0; p = s.parents[p]) ++d;
      depth.push_back(d);
    }
  }
  bool descends(std::size_t child, std::size_t ancestor) const {
    for (int p = s.parents[child]; p >= 0; p = s.parents[p])
      if (static_cast<std::size_t>(p) == ancestor) return true;
    return false;
  }
  // The shallowest joint that `want` accepts, non-helpers before helpers.
  template <typename Want>
  std::optional<std::size_t> shallowest(Want want) const {
    std::optional<std::size_t> best;
    auto rank = [&](std::size_t j) { return std::pair(meaning[j].helper, depth[j]); };
    for (std::size_t j = 0; j < s.size(); ++j)
      if (want(j) && (!best || rank(j) < rank(*best))) best = j;
    return best;
  }
  // The main joint of a chain: its part and side, not an end site, not a helper unless `helpers` (the
  // neck: Reallusion's neck joints are all "NeckTwist"; a limb's twist bone is never its joint).
  std::optional<std::size_t> main(BodyPart part, Side side, bool helpers = false) const {
    return shallowest([&](std::size_t j) {
      return meaning[j].part == part && meaning[j].side == side && !meaning[j].end && (helpers || !meaning[j].helper);
    });
  }
  std::string said(std::size_t j) const { return fmt::format("'{}'", s.names[j]); }
};

std::size_t kinect(std::string_view name) { return *kinect25_skeleton().find(name); }

struct Reader {
  const Rig& rig;
  RigReading out;

  void place(std::string_view target, JointBlend blend, std::string rule, double confidence = kNamed) {
    out.placed[kinect(target)] = Placement{std::move(blend), std::move(rule), true, confidence};
  }
  void place_named(std::string_view target, std::size_t j, double confidence = kNamed) {
    place(target, {{j, 1.0}}, fmt::format("synonym '{}'", rig.meaning[j].word), confidence);
  }
  void problem(std::string text) { out.problems.push_back(std::move(text)); }
  // `child` must hang below `parent` ("a forearm below its upper arm").
  bool below(std::optional<std::size_t> child, std::optional<std::size_t> parent) {
    if (!child || !parent || rig.descends(*child, *parent)) return true;
    problem(fmt::format("{} reads as a {} but does not hang below the {} {}", rig.said(*child),
                        part_name(rig.meaning[*child].part), part_name(rig.meaning[*parent].part),
                        rig.said(*parent)));
    return false;
  }

  void arm(Side side, const std::string& kinect_side) {
    const char* word = side == Side::Left ? "left" : "right";
    auto upper = rig.main(BodyPart::UpperArm, side);
    const auto fore = rig.main(BodyPart::ForeArm, side), hand = rig.main(BodyPart::Hand, side);
    double upper_confidence = kNamed;
    if (!upper && (fore || hand)) {  // "shoulder" where the rig has no upper arm word: Kinect's and SMPL's upper arm
      std::optional<std::size_t> deepest;
      for (std::size_t j = 0; j < rig.s.size(); ++j)
        if (rig.meaning[j].part == BodyPart::Clavicle && rig.meaning[j].side == side && !rig.meaning[j].helper &&
            rig.descends(fore ? *fore : *hand, j) && (!deepest || rig.depth[j] > rig.depth[*deepest]))
          deepest = j;
      upper = deepest, upper_confidence = kNamedUnchecked;
    }
    if (upper && !fore && hand)
      for (std::size_t j = 0; j < rig.s.size(); ++j)
        if (j != *upper && rig.meaning[j].part == BodyPart::UpperArm && rig.meaning[j].side == side &&
            !rig.meaning[j].helper && !rig.meaning[j].end && rig.descends(j, *upper) && rig.descends(*hand, j))
          problem(fmt::format("cannot tell the {} elbow: {} and {} both read as an upper arm", word, rig.said(*upper),
                              rig.said(j)));
    if (!upper) problem(fmt::format("no joint reads as a {} upper arm or shoulder", word));
    if (!fore) problem(fmt::format("no joint reads as a {} forearm or elbow", word));
    if (!hand) problem(fmt::format("no joint reads as a {} hand or wrist", word));
    if (!below(fore, upper) || !below(hand, fore)) return;
    if (upper) place_named("Shoulder" + kinect_side, *upper, upper_confidence);
    if (fore) place_named("Elbow" + kinect_side, *fore);
    if (hand) {
      place_named("Wrist" + kinect_side, *hand);
      fingers(side, kinect_side, *hand);
    }
  }

  // The deepest joint below `j` (itself if none): a finger's tip.
  std::size_t tip(std::size_t j) const {
    std::size_t best = j;
    for (std::size_t k = 0; k < rig.s.size(); ++k)
      if (rig.descends(k, j) && rig.depth[k] > rig.depth[best]) best = k;
    return best;
  }

  void fingers(Side side, const std::string& kinect_side, std::size_t hand) {
    auto first = [&](BodyPart part) {
      return rig.shallowest([&](std::size_t j) {
        return rig.meaning[j].part == part && rig.meaning[j].side == side && rig.descends(j, hand);
      });
    };
    if (const auto middle = first(BodyPart::MiddleFinger)) {
      place_named("Hand" + kinect_side, *middle);
      if (const std::size_t t = tip(*middle); t != *middle)
        place("HandTip" + kinect_side, {{t, 1.0}}, fmt::format("the middle finger's tip"));
    }
    if (const auto thumb = first(BodyPart::Thumb))
      place("Thumb" + kinect_side, {{tip(*thumb), 1.0}}, "the thumb's tip");
  }

  void leg(Side side, const std::string& kinect_side) {
    const char* word = side == Side::Left ? "left" : "right";
    const auto thigh = rig.main(BodyPart::Thigh, side), shin = rig.main(BodyPart::Shin, side),
               foot = rig.main(BodyPart::Foot, side);
    if (!thigh) problem(fmt::format("no joint reads as a {} thigh or hip", word));
    if (!shin) problem(fmt::format("no joint reads as a {} shin, calf or knee", word));
    if (!foot) problem(fmt::format("no joint reads as a {} foot or ankle", word));
    if (!below(shin, thigh) || !below(foot, shin)) return;
    if (thigh) place_named("Hip" + kinect_side, *thigh);
    if (shin) place_named("Knee" + kinect_side, *shin);
    if (!foot) return;
    place_named("Ankle" + kinect_side, *foot);
    const auto toe = rig.shallowest([&](std::size_t j) {
      return rig.meaning[j].part == BodyPart::Toe && rig.meaning[j].side == side && rig.descends(j, *foot);
    });
    if (toe) place_named("Foot" + kinect_side, *toe);
  }

  void spine(std::optional<std::size_t> hip_left, std::optional<std::size_t> hip_right) {
    std::optional<std::size_t> pelvis;
    if (hip_left && hip_right) {
      std::size_t meet = *hip_left;  // where the legs meet
      while (!rig.descends(*hip_right, meet) && rig.s.parents[meet] >= 0)
        meet = static_cast<std::size_t>(rig.s.parents[meet]);
      // The deepest pelvis word at or above the legs' meeting ("CC_Base_Pelvis", not the floor's "BoneRoot").
      for (std::size_t j = 0; j < rig.s.size(); ++j)
        if (rig.meaning[j].part == BodyPart::Pelvis && (j == meet || rig.descends(meet, j)) &&
            (!pelvis || rig.depth[j] > rig.depth[*pelvis]))
          pelvis = j;
      if (pelvis) place_named("SpineBase", *pelvis);
      else place("SpineBase", {{meet, 1.0}}, "where the legs meet", kStructure);
    }
    const auto neck = rig.main(BodyPart::Neck, Side::Centre, true), head = rig.main(BodyPart::Head, Side::Centre);
    if (neck) place_named("Neck", *neck);
    if (!head) problem("no joint reads as the head");
    if (head) {
      const auto end = rig.shallowest([&](std::size_t j) {
        return rig.meaning[j].part == BodyPart::Head && rig.meaning[j].end && rig.descends(j, *head);
      });
      if (end) place("Head", {{*head, 0.5}, {*end, 0.5}}, fmt::format("synonym 'head' and its end"));
      else place_named("Head", *head);
    }
    const auto cl = rig.main(BodyPart::Clavicle, Side::Left), cr = rig.main(BodyPart::Clavicle, Side::Right);
    const auto& placed = out.placed;
    auto on = [&](std::string_view k, std::optional<std::size_t> j) {
      return j && placed[kinect(k)] && placed[kinect(k)]->blend.count(*j) && placed[kinect(k)]->blend.size() == 1;
    };
    if (cl && cr && !on("ShoulderLeft", cl) && !on("ShoulderRight", cr))
      place("SpineShoulder", {{*cl, 0.5}, {*cr, 0.5}}, "between the clavicles");
    spine_mid(pelvis, neck ? neck : head);
  }

  // The spine joint halfway between the pelvis and the shoulders' line, below the neck and not above the pelvis.
  void spine_mid(std::optional<std::size_t> pelvis, std::optional<std::size_t> top) {
    const auto& sl = out.placed[kinect("ShoulderLeft")];
    const auto& sr = out.placed[kinect("ShoulderRight")];
    if (!pelvis || !top || !sl || !sr) return;
    Vec3 mid{};
    for (int k = 0; k < 3; ++k)
      mid[k] = 0.5 * rig.rest[*pelvis][k] +
               0.25 * (rig.rest[sl->blend.begin()->first][k] + rig.rest[sr->blend.begin()->first][k]);
    std::optional<std::size_t> best;
    double nearest = 1e300;
    for (std::size_t j = 0; j < rig.s.size(); ++j) {
      if (rig.meaning[j].part != BodyPart::Spine || rig.meaning[j].side != Side::Centre || rig.meaning[j].helper ||
          !rig.descends(*top, j) || j == *pelvis || rig.descends(*pelvis, j))
        continue;
      double d = 0;
      for (int k = 0; k < 3; ++k) d += (rig.rest[j][k] - mid[k]) * (rig.rest[j][k] - mid[k]);
      if (d < nearest) nearest = d, best = j;
    }
    if (best) place("SpineMid", {{*best, 1.0}}, fmt::format("synonym '{}', halfway up", rig.meaning[*best].word));
  }
};

Vec3 minus(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}

// A placed Kinect joint's rest position (its blend's).
std::optional<Vec3> at(const std::vector<Vec3>& rest, const Placements& placed, std::string_view target) {
  const auto& p = placed[kinect(target)];
  if (!p || !p->by_name) return std::nullopt;
  Vec3 out{};
  for (const auto& [j, w] : p->blend)
    for (int k = 0; k < 3; ++k) out[k] += w * rest[j][k];
  return out;
}

}  // namespace

std::vector<Vec3> rest_positions(const Skeleton& s) {
  std::vector<Vec3> out(s.size(), Vec3{0, 0, 0});
  if (s.rest_offsets.size() != s.size()) return out;
  for (std::size_t j = 0; j < s.size(); ++j)
    for (int p = static_cast<int>(j); p >= 0; p = s.parents[p])
      for (int k = 0; k < 3; ++k) out[j][k] += s.rest_offsets[p][k];
  return out;
}

RigReading read_rig_by_meaning(const Skeleton& source) {
  const Rig rig(source);
  Reader r{rig, {Placements(kinect25_skeleton().size()), {}}};
  r.arm(Side::Left, "Left");
  r.arm(Side::Right, "Right");
  r.leg(Side::Left, "Left");
  r.leg(Side::Right, "Right");
  auto main_source = [&](std::string_view k) -> std::optional<std::size_t> {
    const auto& p = r.out.placed[kinect(k)];
    return p ? std::optional(p->blend.begin()->first) : std::nullopt;
  };
  r.spine(main_source("HipLeft"), main_source("HipRight"));
  for (std::string& message : side_contradictions(source, r.out.placed)) r.problem(std::move(message));
  // Without toes the body has no facing to check the sides by.
  const bool faced = at(rig.rest, r.out.placed, "FootLeft") && at(rig.rest, r.out.placed, "FootRight");
  for (auto& p : r.out.placed)
    if (p && !faced) p->confidence = std::min(p->confidence, kNamedUnchecked);
  return r.out;
}

std::vector<std::string> side_contradictions(const Skeleton& source, const Placements& placed) {
  const std::vector<Vec3> rest = rest_positions(source);
  const auto base = at(rest, placed, "SpineBase"), head = at(rest, placed, "Head");
  if (!base || !head) return {};
  const Vec3 up = minus(*head, *base);
  Vec3 forward{};
  for (const char* side : {"Left", "Right"}) {
    const auto ankle = at(rest, placed, std::string("Ankle") + side);
    const auto toe = at(rest, placed, std::string("Foot") + side);
    if (!ankle || !toe) return {};
    const Vec3 d = minus(*toe, *ankle);
    const double along = dot(d, up) / std::max(dot(up, up), 1e-12);
    for (int k = 0; k < 3; ++k) forward[k] += d[k] - along * up[k];
  }
  const Vec3 left = cross(up, forward);
  const double scale = std::sqrt(dot(left, left));
  if (scale < 1e-9) return {};
  std::vector<std::string> out;
  for (const char* joint : {"Shoulder", "Elbow", "Wrist", "Hip", "Knee", "Ankle"})
    for (const char* side : {"Left", "Right"}) {
      const std::string target = std::string(joint) + side;
      const auto p = at(rest, placed, target);
      if (!p) continue;
      const double lateral = dot(minus(*p, *base), left) / scale;  // metres toward the body's left
      if ((side[0] == 'L' ? lateral : -lateral) >= -0.01) continue;
      const auto& where = placed[kinect(target)];
      std::vector<std::string> names;
      for (const auto& [j, w] : where->blend) names.push_back(source.names[j]);
      out.push_back(fmt::format("'{}' is named for the {} side ({}) but lies {:.0f} cm to the body's {} (the body "
                                "faces the way its toes point)",
                                fmt::join(names, "' + '"), side[0] == 'L' ? "left" : "right", target,
                                std::abs(lateral) * 100, side[0] == 'L' ? "right" : "left"));
    }
  return out;
}

}  // namespace chor
