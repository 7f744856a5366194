#include "motion/rig_reading.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "motion/joint_names.hpp"

namespace chor {

namespace {

struct Rig {
  const Skeleton& s;
  std::vector<JointMeaning> meaning;
  std::vector<int> depth;
  std::vector<Point3> rest;

  explicit Rig(const Skeleton& skeleton) : s(skeleton), rest(rest_positions(skeleton)) {
    for (std::size_t j = 0; j < s.size(); ++j) {
      meaning.push_back(read_joint_name(s.names[j]));
      depth.push_back(joint_depth(s, j));
    }
  }
  bool descends(std::size_t child, std::size_t ancestor) const { return chor::descends(s, child, ancestor); }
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

struct Reader {
  const Rig& rig;
  RigReading out;

  void place(std::string_view target, JointBlend blend, std::string rule, double confidence = kSynonym) {
    out.placed[kinect25_joint(target)] = Placement{std::move(blend), std::move(rule), true, confidence};
  }
  void place_named(std::string_view target, std::size_t j, double confidence = kSynonym) {
    place(target, {{j, 1.0}}, fmt::format("synonym '{}'", rig.meaning[j].word), confidence);
  }
  void problem(std::string text) { out.problems.push_back(std::move(text)); }
  // The source joint a Kinect joint was placed on (its first, for a blend).
  std::optional<std::size_t> source_of(std::string_view target) const {
    const auto& p = out.placed[kinect25_joint(target)];
    return p ? std::optional(p->blend.begin()->first) : std::nullopt;
  }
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
    double upper_confidence = kSynonym;
    if (!upper && (fore || hand)) {  // "shoulder" where the rig has no upper arm word: Kinect's and SMPL's upper arm
      std::optional<std::size_t> deepest;
      for (std::size_t j = 0; j < rig.s.size(); ++j)
        if (rig.meaning[j].part == BodyPart::Clavicle && rig.meaning[j].side == side && !rig.meaning[j].helper &&
            rig.descends(fore ? *fore : *hand, j) && (!deepest || rig.depth[j] > rig.depth[*deepest]))
          deepest = j;
      upper = deepest, upper_confidence = kUnchecked;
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
        place("HandTip" + kinect_side, {{t, 1.0}}, "the middle finger's tip");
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

  void spine() {
    const auto hip_left = source_of("HipLeft"), hip_right = source_of("HipRight");
    std::optional<std::size_t> pelvis;
    if (hip_left && hip_right) {
      const std::size_t meet = common_ancestor(rig.s, *hip_left, *hip_right);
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
      if (end) place("Head", {{*head, 0.5}, {*end, 0.5}}, "synonym 'head' and its end");
      else place_named("Head", *head);
    }
    const auto cl = rig.main(BodyPart::Clavicle, Side::Left), cr = rig.main(BodyPart::Clavicle, Side::Right);
    // Not where a "shoulder" word was read as the upper arm (Kinect's, SMPL's).
    if (cl && cr && cl != source_of("ShoulderLeft") && cr != source_of("ShoulderRight"))
      place("SpineShoulder", {{*cl, 0.5}, {*cr, 0.5}}, "between the clavicles");
    spine_mid(pelvis, neck ? neck : head);
  }

  // The spine joint halfway between the pelvis and the shoulders' line, below the neck and not above the pelvis.
  void spine_mid(std::optional<std::size_t> pelvis, std::optional<std::size_t> top) {
    const auto sl = source_of("ShoulderLeft"), sr = source_of("ShoulderRight");
    if (!pelvis || !top || !sl || !sr) return;
    const Point3 mid = rig.rest[*pelvis] * 0.5 + (rig.rest[*sl] + rig.rest[*sr]) * 0.25;
    std::optional<std::size_t> best;
    double nearest = 1e300;
    for (std::size_t j = 0; j < rig.s.size(); ++j) {
      if (rig.meaning[j].part != BodyPart::Spine || rig.meaning[j].side != Side::Centre || rig.meaning[j].helper ||
          !rig.descends(*top, j) || j == *pelvis || rig.descends(*pelvis, j))
        continue;
      if (const double d = (rig.rest[j] - mid).norm(); d < nearest) nearest = d, best = j;
    }
    if (best) place("SpineMid", {{*best, 1.0}}, fmt::format("synonym '{}', halfway up", rig.meaning[*best].word));
  }
};

// A placed Kinect joint's rest position (its blend's).
std::optional<Point3> at(const std::vector<Point3>& rest, const Placements& placed, std::string_view target) {
  const auto& p = placed[kinect25_joint(target)];
  if (!p || !p->by_name) return std::nullopt;
  Point3 out{0, 0, 0};
  for (const auto& [j, w] : p->blend) out = out + rest[j] * w;
  return out;
}

}  // namespace

std::vector<Point3> rest_positions(const Skeleton& s) {
  std::vector<Point3> out(s.size(), Point3{0, 0, 0});
  if (s.rest_offsets.size() != s.size()) return out;
  for (std::size_t j = 0; j < s.size(); ++j)
    for (int p = static_cast<int>(j); p >= 0; p = s.parents[p])
      out[j] = out[j] + Point3{s.rest_offsets[p][0], s.rest_offsets[p][1], s.rest_offsets[p][2]};
  return out;
}

RigReading read_rig_by_meaning(const Skeleton& source) {
  const Rig rig(source);
  Reader r{rig, {Placements(kinect25_skeleton().size()), {}}};
  r.arm(Side::Left, "Left");
  r.arm(Side::Right, "Right");
  r.leg(Side::Left, "Left");
  r.leg(Side::Right, "Right");
  r.spine();
  // Without toes the body has no facing to check the sides by.
  const bool faced = at(rig.rest, r.out.placed, "FootLeft") && at(rig.rest, r.out.placed, "FootRight");
  for (auto& p : r.out.placed)
    if (p && !faced) p->confidence = std::min(p->confidence, kUnchecked);
  return r.out;
}

std::vector<std::string> side_contradictions(const Skeleton& source, const Placements& placed) {
  const std::vector<Point3> rest = rest_positions(source);
  const auto base = at(rest, placed, "SpineBase"), head = at(rest, placed, "Head");
  if (!base || !head) return {};
  const Point3 up = *head - *base;
  Point3 forward{0, 0, 0};  // the toes' way, level
  for (const char* side : {"Left", "Right"}) {
    const auto ankle = at(rest, placed, std::string("Ankle") + side);
    const auto toe = at(rest, placed, std::string("Foot") + side);
    if (!ankle || !toe) return {};
    const Point3 d = *toe - *ankle;
    forward = forward + d - up * (d.dot(up) / std::max(up.dot(up), 1e-12));
  }
  const Point3 left = up.cross(forward);
  const double scale = left.norm();
  if (scale < 1e-9) return {};
  std::vector<std::string> out;
  for (const char* joint : {"Shoulder", "Elbow", "Wrist", "Hip", "Knee", "Ankle"})
    for (const char* side : {"Left", "Right"}) {
      const std::string target = std::string(joint) + side;
      const auto p = at(rest, placed, target);
      if (!p) continue;
      const double lateral = (*p - *base).dot(left) / scale;  // metres toward the body's left
      if ((side[0] == 'L' ? lateral : -lateral) >= -0.01) continue;
      const auto& where = placed[kinect25_joint(target)];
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
