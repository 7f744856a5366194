#include "motion/joint_conventions.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <map>
#include <optional>
#include <string_view>
#include <tuple>

#include "common/errors.hpp"
#include "motion/joint_names.hpp"
#include "motion/rig_reading.hpp"
#include "motion/rig_structure.hpp"

namespace chor {

namespace {

// A Kinect joint ('*' in it: both sides) and the source names that place it,
// in normalized form ('*': the side's spelling). An alternative of several
// names places the joint at their mean; the first alternative found wins.
struct Rule {
  std::string_view target;
  std::vector<std::vector<std::string_view>> alternatives;
};

struct Convention {
  std::string_view name;
  std::vector<std::pair<std::string_view, std::string_view>> sides;  // (left, right) spellings
  std::vector<Rule> rules;
};

// The joints without which no figure can be drawn: they must come by name.
constexpr std::string_view kRequired[] = {"SpineBase", "Head", "Shoulder*", "Elbow*",
                                          "Wrist*",    "Hip*", "Knee*",     "Ankle*"};

// Where each convention puts Kinect's landmarks. Kinect's Head is the head's
// centre (the eyes, or halfway up to the head's end); HandLeft the palm, at
// the middle finger's base; FootLeft the toes; SpineShoulder between the
// collar bones.
Convention cmu() {
  return {"cmu",
          {{"l", "r"}},
          {{"SpineBase", {{"hip"}, {"hips"}}},
           {"SpineMid", {{"abdomen"}}},
           {"Neck", {{"neck"}}},
           {"Head", {{"lefteye", "righteye"}, {"head"}}},
           {"SpineShoulder", {{"lcollar", "rcollar"}}},
           {"Shoulder*", {{"*shldr"}}},
           {"Elbow*", {{"*forearm"}}},
           {"Wrist*", {{"*hand"}}},
           {"Hand*", {{"*mid1"}}},
           {"HandTip*", {{"*mid2end"}}},
           {"Thumb*", {{"*thumb2end"}}},
           {"Hip*", {{"*thigh"}}},
           {"Knee*", {{"*shin"}}},
           {"Ankle*", {{"*foot"}}},
           {"Foot*", {{"*footend"}}}}};
}

Convention mixamo() {
  return {"mixamo",
          {{"left", "right"}},
          {{"SpineBase", {{"hips"}}},
           {"SpineMid", {{"spine1"}, {"spine"}}},
           {"Neck", {{"neck"}}},
           {"Head", {{"head", "headtopend"}, {"head", "headend"}, {"head"}}},
           {"SpineShoulder", {{"leftshoulder", "rightshoulder"}}},
           {"Shoulder*", {{"*arm"}}},
           {"Elbow*", {{"*forearm"}}},
           {"Wrist*", {{"*hand"}}},
           {"Hand*", {{"*handmiddle1"}, {"*fingerbase"}}},
           {"HandTip*", {{"*handmiddle4"}, {"*handmiddle3end"}, {"*handmiddle4end"}}},
           {"Thumb*", {{"*handthumb4"}, {"*handthumb3end"}, {"*handthumb4end"}}},
           {"Hip*", {{"*upleg"}}},
           {"Knee*", {{"*leg"}}},
           {"Ankle*", {{"*foot"}}},
           {"Foot*", {{"*toeend"}, {"*toebaseend"}, {"*toebase"}}}}};
}

Convention game_rig() {
  return {"hips-upperarm_l",  // Bandai Namco's and many game rigs'
          {{"l", "r"}},
          {{"SpineBase", {{"hips"}, {"pelvis"}}},
           {"SpineMid", {{"spine"}}},
           {"Neck", {{"neck"}}},
           {"Head", {{"head", "headend"}, {"head"}}},
           {"SpineShoulder", {{"shoulderl", "shoulderr"}}},
           {"Shoulder*", {{"upperarm*"}}},
           {"Elbow*", {{"lowerarm*"}}},
           {"Wrist*", {{"hand*"}}},
           {"HandTip*", {{"hand*end"}}},
           {"Hip*", {{"upperleg*"}}},
           {"Knee*", {{"lowerleg*"}}},
           {"Ankle*", {{"foot*"}}},
           {"Foot*", {{"toes*end"}, {"toes*"}, {"toe*end"}, {"toe*"}}}}};
}

Convention blender() {
  return {"blender .L/_l",  // Blender's and Rigify's bones, Unreal's mannequin
          {{"l", "r"}},
          {{"SpineBase", {{"pelvis"}, {"hips"}, {"spine"}}},
           {"SpineMid", {{"spine002"}, {"spine02"}, {"spine001"}, {"spine01"}}},
           {"Neck", {{"neck"}, {"neck01"}, {"spine004"}}},
           {"Head", {{"head", "headend"}, {"head"}, {"spine006"}}},
           {"SpineShoulder", {{"shoulderl", "shoulderr"}, {"claviclel", "clavicler"}}},
           {"Shoulder*", {{"upperarm*"}}},
           {"Elbow*", {{"forearm*"}, {"lowerarm*"}}},
           {"Wrist*", {{"hand*"}}},
           {"Hand*", {{"fmiddle01*"}, {"middle01*"}}},
           {"HandTip*", {{"fmiddle03*end"}, {"middle03*end"}}},
           {"Thumb*", {{"thumb03*end"}, {"thumb03*"}}},
           {"Hip*", {{"thigh*"}}},
           {"Knee*", {{"shin*"}, {"calf*"}}},
           {"Ankle*", {{"foot*"}}},
           {"Foot*", {{"toe*end"}, {"toe*"}, {"ball*end"}, {"ball*"}}}}};
}

Convention kinect() {
  return {"kinect",
          {{"left", "right"}},
          {{"SpineBase", {{"spinebase"}}},
           {"SpineMid", {{"spinemid"}}},
           {"Neck", {{"neck"}}},
           {"Head", {{"head"}}},
           {"SpineShoulder", {{"spineshoulder"}}},
           {"Shoulder*", {{"shoulder*"}}},
           {"Elbow*", {{"elbow*"}}},
           {"Wrist*", {{"wrist*"}}},
           {"Hand*", {{"hand*"}}},
           {"HandTip*", {{"handtip*"}}},
           {"Thumb*", {{"thumb*"}}},
           {"Hip*", {{"hip*"}}},
           {"Knee*", {{"knee*"}}},
           {"Ankle*", {{"ankle*"}}},
           {"Foot*", {{"foot*"}}}}};
}

Convention smpl() {
  return {"smpl",
          {{"left", "right"}, {"l", "r"}},
          {{"SpineBase", {{"pelvis"}}},
           {"SpineMid", {{"spine2"}, {"spine1"}}},
           {"Neck", {{"neck"}}},
           {"Head", {{"head", "headend"}, {"head"}}},
           {"SpineShoulder", {{"leftcollar", "rightcollar"}, {"lcollar", "rcollar"}, {"spine3"}}},
           {"Shoulder*", {{"*shoulder"}}},
           {"Elbow*", {{"*elbow"}}},
           {"Wrist*", {{"*wrist"}}},
           {"Hand*", {{"*hand"}}},
           {"HandTip*", {{"*handend"}}},
           {"Hip*", {{"*hip"}}},
           {"Knee*", {{"*knee"}}},
           {"Ankle*", {{"*ankle"}}},
           {"Foot*", {{"*foot"}}}}};
}

const std::vector<Convention>& conventions() {
  static const std::vector<Convention> all = {cmu(), mixamo(), game_rig(), blender(), kinect(), smpl()};
  return all;
}

// One convention's placement of every Kinect joint it could place.
struct Match {
  std::string_view convention;
  Placements placed;  // by Kinect joint
  int by_name = 0, structure = 0;
};

std::string with_side(std::string_view pattern, std::string_view side) {
  std::string out(pattern);
  if (const auto star = out.find('*'); star != std::string::npos) out.replace(star, 1, side);
  return out;
}

// The source joints by normalized name, the shallowest first where several
// share one.
class NameIndex {
 public:
  explicit NameIndex(const Skeleton& s) : skeleton_(s) {
    for (std::size_t j = 0; j < s.size(); ++j) by_name_[normalized_joint_name(s.names[j])].push_back(j);
    for (auto& [name, joints] : by_name_)
      std::stable_sort(joints.begin(), joints.end(), [&](std::size_t a, std::size_t b) { return depth(a) < depth(b); });
  }
  std::optional<std::size_t> find(const std::string& normalized) const {
    const auto it = by_name_.find(normalized);
    return it == by_name_.end() ? std::nullopt : std::optional(it->second.front());
  }
  int depth(std::size_t j) const { return joint_depth(skeleton_, j); }
  bool descends(std::size_t child, std::size_t ancestor) const { return chor::descends(skeleton_, child, ancestor); }

 private:
  const Skeleton& skeleton_;
  std::map<std::string, std::vector<std::size_t>> by_name_;
};

// The first alternative whose names are all present, as a placement.
std::optional<Placement> place_by_name(const Convention& c, const Rule& rule, std::string_view side,
                                       const NameIndex& index) {
  for (const auto& alternative : rule.alternatives) {
    JointBlend blend;
    std::vector<std::string> names;
    for (std::string_view pattern : alternative) {
      const std::string name = with_side(pattern, side);
      const auto j = index.find(name);
      if (!j) break;
      blend[*j] += 1.0 / static_cast<double>(alternative.size());
      names.push_back(name);
    }
    if (names.size() == alternative.size())
      return Placement{blend, fmt::format("{}: {}", c.name, fmt::join(names, " + ")), true};
  }
  return std::nullopt;
}

Match match_by_name(const Convention& c, const NameIndex& index) {
  Match m{c.name, Placements(kinect25_skeleton().size()), 0, 0};
  for (const Rule& rule : c.rules) {
    const bool sided = rule.target.find('*') != std::string_view::npos;
    for (const char* kinect_side : sided ? std::vector<const char*>{"Left", "Right"} : std::vector<const char*>{""}) {
      const std::size_t t = kinect25_joint(with_side(rule.target, kinect_side));
      for (const auto& [left, right] : c.sides) {
        const std::string_view side = std::string_view(kinect_side) == "Right" ? right : left;
        if ((m.placed[t] = place_by_name(c, rule, side, index))) break;
      }
      if (m.placed[t]) ++m.by_name;
    }
  }
  return m;
}

// sum of coefficient x placement, over the placements named.
JointBlend combine(const Match& m, std::initializer_list<std::pair<std::string_view, double>> terms) {
  JointBlend out;
  for (const auto& [joint, coefficient] : terms)
    for (const auto& [j, w] : m.placed[kinect25_joint(joint)]->blend) out[j] += coefficient * w;
  return out;
}

void synthesise(Match& m, std::string_view joint, std::string_view why,
                std::initializer_list<std::pair<std::string_view, double>> terms) {
  std::optional<Placement>& p = m.placed[kinect25_joint(joint)];
  if (!p) p = Placement{combine(m, terms), fmt::format("synthesised: {}", why), false, kSynthesised};
}

// Kinect joints the rig lacks, from the joints around them, in an order
// where each needs only joints placed before it.
void synthesise_missing(Match& m) {
  synthesise(m, "SpineShoulder", "between the shoulders", {{"ShoulderLeft", 0.5}, {"ShoulderRight", 0.5}});
  synthesise(m, "SpineMid", "halfway up the spine", {{"SpineBase", 0.5}, {"SpineShoulder", 0.5}});
  synthesise(m, "Neck", "between the spine's top and the head", {{"SpineShoulder", 0.5}, {"Head", 0.5}});
  for (const std::string side : {"Left", "Right"}) {
    const std::string wrist = "Wrist" + side, elbow = "Elbow" + side, hand = "Hand" + side;
    synthesise(m, hand, "along the forearm beyond the wrist", {{wrist, 1.4}, {elbow, -0.4}});
    synthesise(m, "HandTip" + side, "along the hand beyond the palm", {{hand, 1.9}, {wrist, -0.9}});
    synthesise(m, "Thumb" + side, "between the wrist and the palm's end", {{hand, 0.7}, {wrist, 0.3}});
    synthesise(m, "Foot" + side, "at the ankle (no toe joint)", {{"Ankle" + side, 1.0}});
  }
}

// Kinect bones whose source joints lie on one branch of the source tree, the
// child's below the parent's: how well the convention fits the tree.
int structure_score(const Match& m, const NameIndex& index) {
  int score = 0;
  const Skeleton& k = kinect25_skeleton();
  auto main_source = [](const Placement& p) {
    return std::max_element(p.blend.begin(), p.blend.end(), [](auto& a, auto& b) { return a.second < b.second; })
        ->first;
  };
  for (const auto& [parent, child] : k.bones()) {
    const auto &a = m.placed[parent], &b = m.placed[child];
    if (a && b && a->by_name && b->by_name && index.descends(main_source(*b), main_source(*a))) ++score;
  }
  return score;
}

std::vector<std::string> required_joints() {
  std::vector<std::string> out;
  for (std::string_view r : kRequired)
    for (const char* side : r.find('*') == std::string_view::npos ? std::vector<const char*>{""}
                                                                  : std::vector<const char*>{"Left", "Right"})
      out.push_back(with_side(r, side));
  return out;
}

std::vector<std::string> missing_required(const Match& m) {
  std::vector<std::string> out;
  for (const std::string& name : required_joints())
    if (!m.placed[kinect25_joint(name)]) out.push_back(name);
  return out;
}

// The core joints as a --joint-map to write: what `placed` put them on, "?" where it could not.
std::string map_to_write(const Placements& placed, const Skeleton& source) {
  std::vector<std::string> entries;
  for (const std::string& name : required_joints()) {
    const auto& p = placed[kinect25_joint(name)];
    std::vector<std::string> sources;
    if (p && p->by_name)
      for (const auto& [j, w] : p->blend) sources.push_back(fmt::format("\"{}\"", source.names[j]));
    const std::string value = sources.empty()       ? "\"?\""
                              : sources.size() == 1 ? sources[0]
                                                    : fmt::format("[{}]", fmt::join(sources, ", "));
    entries.push_back(fmt::format("\"{}\": {}", name, value));
  }
  return fmt::format("{{{}}}", fmt::join(entries, ", "));
}

std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

// The source name, of those no joint was placed on, nearest to any name
// `convention` would have used for `target`; "" if none is near (more than
// half the letters differ).
std::string nearest_name(const Convention& c, const std::string& target, const Match& m, const Skeleton& source) {
  std::vector<bool> used(source.size(), false);
  for (const auto& p : m.placed)
    if (p)
      for (const auto& [j, w] : p->blend) used[j] = true;
  const bool right = target.ends_with("Right");
  std::size_t best = std::string::npos;
  std::string nearest;
  for (const Rule& rule : c.rules)
    for (const auto& [left_spelling, right_spelling] : c.sides) {
      if (with_side(rule.target, right ? "Right" : "Left") != target) continue;
      for (const auto& alternative : rule.alternatives)
        for (std::string_view pattern : alternative) {
          const std::string wanted = with_side(pattern, right ? right_spelling : left_spelling);
          for (std::size_t j = 0; j < source.size(); ++j)
            if (const std::size_t d = edit_distance(wanted, normalized_joint_name(source.names[j]));
                !used[j] && d < best && 2 * d <= wanted.size())
              best = d, nearest = source.names[j];
        }
    }
  return nearest;
}

[[noreturn]] void throw_no_convention(const Match& nearest, const Skeleton& source, const std::string& file,
                                     const std::string& by_meaning, const std::string& map) {
  const Convention& c = *std::find_if(conventions().begin(), conventions().end(),
                                      [&](const Convention& x) { return x.name == nearest.convention; });
  std::vector<std::string> missing = missing_required(nearest), seen;
  for (const std::string& target : missing)
    if (const std::string name = nearest_name(c, target, nearest, source); !name.empty())
      seen.push_back(fmt::format("{} ~ '{}'", target, name));
  throw InputError(
      file, 0, "skeleton",
      fmt::format("cannot be put on the kinect25 skeleton: no joint-naming convention fits its {} joints; the "
                  "nearest, '{}', cannot place {}{}; read {}; give --joint-map FILE.json (for this rig: {}, each ? one "
                  "of its joints) or --skeleton native",
                  source.size(), c.name, fmt::join(missing, ", "),
                  seen.empty() ? "" : fmt::format(" (nearest names seen: {})", fmt::join(seen, ", ")),
                  by_meaning, map));
}

bool same_map(const Match& a, const Match& b) {
  for (std::size_t t = 0; t < a.placed.size(); ++t)
    if (a.placed[t]->blend != b.placed[t]->blend) return false;
  return true;
}

JointMap to_joint_map(const Match& m, const Skeleton& source) {
  JointMap map{std::string(m.convention), {}};
  const Skeleton& k = kinect25_skeleton();
  for (std::size_t t = 0; t < k.size(); ++t) {
    MappedJoint joint{k.names[t], {}, {}, m.placed[t]->rule, m.placed[t]->confidence};
    for (const auto& [j, w] : m.placed[t]->blend) {
      joint.sources.push_back(source.names[j]);
      joint.weights.push_back(w);
    }
    map.targets.push_back(std::move(joint));
  }
  return map;
}

// A reading as a convention's match, its missing joints synthesised where it placed the core joints
// (`problems` says why not).
Match as_match(std::string_view name, RigReading reading, std::vector<std::string>& problems) {
  Match m{name, std::move(reading.placed), 0, 0};
  m.by_name = static_cast<int>(std::count_if(m.placed.begin(), m.placed.end(), [](auto& p) { return p && p->by_name; }));
  if (reading.problems.empty())
    for (const std::string& joint : missing_required(m)) reading.problems.push_back(joint + " is not placed");
  problems = std::move(reading.problems);
  if (problems.empty()) synthesise_missing(m);
  return m;
}

// Where the names put a key joint on another source joint than the structure alone would, the names'
// choice stands, less sure, and the map says what the structure said.
void check_against_structure(Match& m, const Skeleton& source) {
  const RigReading structure = read_rig_by_structure(source);
  if (!structure.problems.empty()) return;
  for (const char* joint : {"Shoulder", "Elbow", "Wrist", "Hip", "Knee", "Ankle"})
    for (const char* side : {"Left", "Right"}) {
      const std::size_t t = kinect25_joint(std::string(joint) + side);
      auto& named = m.placed[t];
      const auto& built = structure.placed[t];
      if (!named || !built || !named->by_name || named->blend.size() != 1 || built->blend.size() != 1) continue;
      if (named->blend.begin()->first == built->blend.begin()->first) continue;
      named->confidence = std::min(named->confidence, kDisputed);
      named->rule += fmt::format("; the structure says {}", source.names[built->blend.begin()->first]);
    }
}

// Fewer than four joints whose names name a body part ("b001", "b002" ...): the structure alone must say.
bool names_say_nothing(const Skeleton& source) {
  int parts = 0;
  for (const std::string& name : source.names) parts += read_joint_name(name).part != BodyPart::Unknown;
  return parts < 4;
}

}  // namespace

std::string normalized_joint_name(const std::string& name) {
  std::string_view n = name;
  if (const auto cut = n.find_last_of(":|"); cut != std::string_view::npos) n.remove_prefix(cut + 1);
  if (n.starts_with("DEF-")) n.remove_prefix(4);  // Rigify's deform bones
  std::string out;
  for (char ch : n)
    if (ch != '_' && ch != '.' && ch != '-' && ch != ' ')
      out += static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  return out;
}

MapChoice kinect25_map_for(const Skeleton& source, const std::string& file) {
  const NameIndex index(source);
  std::vector<Match> fits;
  std::optional<Match> nearest;
  for (const Convention& c : conventions()) {
    Match m = match_by_name(c, index);
    if (!nearest || m.by_name > nearest->by_name) nearest = m;
    if (!missing_required(m).empty()) continue;
    m.structure = structure_score(m, index);
    synthesise_missing(m);
    fits.push_back(std::move(m));
  }
  if (fits.empty()) {
    const bool nameless = names_say_nothing(source);
    std::vector<std::string> problems;
    Match read = nameless ? as_match("by structure", read_rig_by_structure(source), problems)
                          : as_match("by meaning", read_rig_by_meaning(source), problems);
    if (!problems.empty())
      throw_no_convention(*nearest, source, file,
                          fmt::format("by {}, {}", nameless ? "structure" : "meaning", fmt::join(problems, "; ")),
                          map_to_write(read.placed, source));
    fits.push_back(std::move(read));
  }
  std::stable_sort(fits.begin(), fits.end(), [](const Match& a, const Match& b) {
    return std::tie(a.by_name, a.structure) > std::tie(b.by_name, b.structure);
  });
  if (fits.size() > 1 && fits[0].by_name == fits[1].by_name && fits[0].structure == fits[1].structure &&
      !same_map(fits[0], fits[1]))
    throw InputError(file, 0, "skeleton",
                     fmt::format("its joint names fit the '{}' and '{}' conventions equally ({} Kinect joints "
                                 "each) with different maps; give --joint-map FILE.json",
                                 fits[0].convention, fits[1].convention, fits[0].by_name));
  Match& best = fits.front();
  if (best.convention != "by structure") check_against_structure(best, source);
  if (const auto wrong = side_contradictions(source, best.placed); !wrong.empty())
    throw InputError(file, 0, "skeleton",
                     fmt::format("its joint names contradict its structure ('{}' map): {}; give --joint-map FILE.json",
                                 best.convention, fmt::join(wrong, "; ")));
  MapChoice choice{to_joint_map(best, source), best.by_name, {}};
  for (std::size_t t = 0; t < best.placed.size(); ++t)
    if (!best.placed[t]->by_name) choice.synthesised.push_back(kinect25_skeleton().names[t]);
  return choice;
}

std::string describe(const MapChoice& choice) {
  std::string out = fmt::format("joint map '{}': {} of {} Kinect joints {}", choice.map.name, choice.by_name,
                                choice.map.targets.size(), choice.map.name == "by structure" ? "by structure" : "by name");
  if (!choice.synthesised.empty()) out += fmt::format(", synthesised {}", fmt::join(choice.synthesised, ", "));
  out += "\n";
  for (const MappedJoint& m : choice.map.targets) {
    const bool alone = m.sources.size() == 1 && (m.weights.empty() || m.weights[0] == 1.0);
    std::string sources = alone ? m.sources[0] : "";
    for (std::size_t i = 0; !alone && i < m.sources.size(); ++i) {
      const double w = m.weights.empty() ? 1.0 / static_cast<double>(m.sources.size()) : m.weights[i];
      sources +=
          fmt::format("{}{:g} {}", i == 0 ? (w < 0 ? "-" : "") : (w < 0 ? " - " : " + "), std::abs(w), m.sources[i]);
    }
    out += fmt::format("  {:<14} <- {:<44} {:.2f} ({})\n", m.target, sources, m.confidence, m.rule);
  }
  return out;
}

}  // namespace chor
