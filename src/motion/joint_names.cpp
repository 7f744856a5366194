#include "motion/joint_names.hpp"

#include <algorithm>
#include <cctype>
#include <map>
#include <optional>
#include <span>

namespace chor {

namespace {

bool is_lower(char c) { return std::islower(static_cast<unsigned char>(c)) != 0; }
bool is_upper(char c) { return std::isupper(static_cast<unsigned char>(c)) != 0; }
bool is_digit(char c) { return std::isdigit(static_cast<unsigned char>(c)) != 0; }
bool is_alnum(char c) { return std::isalnum(static_cast<unsigned char>(c)) != 0; }

// Words at separators, case changes ("lShldr", "LThigh": l|Shldr, L|Thigh)
// and letter/digit boundaries ("Spine01", "Toe0Nub").
std::vector<std::string> split_words(std::string_view n) {
  std::vector<std::string> out;
  std::string word;
  auto flush = [&] {
    if (!word.empty()) out.push_back(word);
    word.clear();
  };
  for (std::size_t i = 0; i < n.size(); ++i) {
    const char c = n[i];
    if (!is_alnum(c)) {
      flush();
      continue;
    }
    if (!word.empty()) {
      const char p = n[i - 1];  // the name's own case
      const bool lower_to_upper = is_upper(c) && !is_upper(p) && !is_digit(p);
      const bool acronym_end = is_upper(c) && is_upper(p) && i + 1 < n.size() && is_lower(n[i + 1]);
      if (lower_to_upper || acronym_end || is_digit(c) != is_digit(p)) flush();
    }
    word += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  }
  flush();
  return out;
}

using Words = std::span<const std::string_view>;

// Words that mark a helper bone, an end site, and joints that are no body joint (face, hair, clothes, props).
constexpr std::string_view kHelperWords[] = {"twist", "roll", "share", "helper", "bulge", "ik",
                                             "pole", "target", "ctrl", "control", "mch", "adj",
                                             "sec", "corrective", "aux", "fix", "offset"};
constexpr std::string_view kEndWords[] = {"end", "nub", "tip", "site"};
constexpr std::string_view kNotBodyWords[] = {"jaw", "eye", "tongue", "teeth", "facial", "face", "hair",
                                              "breast", "bust", "skirt", "cloth", "weapon", "prop", "camera",
                                              "light", "nose", "lip", "brow", "cheek", "ear"};
// What else the glued forms are split by, beside the part words and those above.
constexpr std::string_view kOtherWords[] = {"left", "right", "l", "r", "upper", "up", "lower",
                                            "fore", "base", "bone", "bend", "top", "heel", "metatarsals"};

bool in(std::string_view w, Words set) { return std::find(set.begin(), set.end(), w) != set.end(); }

// The part each part word names on its own ("arm", "leg" and "hip" as read with no word before them).
const std::map<std::string_view, BodyPart>& part_words() {
  static const std::map<std::string_view, BodyPart> parts = {
      {"thigh", BodyPart::Thigh},       {"femur", BodyPart::Thigh},     {"calf", BodyPart::Shin},
      {"shin", BodyPart::Shin},         {"knee", BodyPart::Shin},       {"tibia", BodyPart::Shin},
      {"foot", BodyPart::Foot},         {"ankle", BodyPart::Foot},      {"toe", BodyPart::Toe},
      {"toes", BodyPart::Toe},          {"ball", BodyPart::Toe},        {"clavicle", BodyPart::Clavicle},
      {"collar", BodyPart::Clavicle},   {"shoulder", BodyPart::Clavicle}, {"shldr", BodyPart::UpperArm},
      {"elbow", BodyPart::ForeArm},     {"hand", BodyPart::Hand},       {"wrist", BodyPart::Hand},
      {"pelvis", BodyPart::Pelvis},     {"hips", BodyPart::Pelvis},     {"root", BodyPart::Pelvis},
      {"spine", BodyPart::Spine},       {"waist", BodyPart::Spine},     {"abdomen", BodyPart::Spine},
      {"chest", BodyPart::Spine},       {"torso", BodyPart::Spine},     {"ribs", BodyPart::Spine},
      {"belly", BodyPart::Spine},       {"lumbar", BodyPart::Spine},    {"thorax", BodyPart::Spine},
      {"neck", BodyPart::Neck},         {"head", BodyPart::Head},       {"thumb", BodyPart::Thumb},
      {"middle", BodyPart::MiddleFinger}, {"mid", BodyPart::MiddleFinger}, {"index", BodyPart::Finger},
      {"ring", BodyPart::Finger},       {"pinky", BodyPart::Finger},    {"little", BodyPart::Finger},
      {"finger", BodyPart::Finger},     {"arm", BodyPart::UpperArm},    {"leg", BodyPart::Shin},
      {"hip", BodyPart::Pelvis}};
  return parts;
}

bool known(std::string_view w) {
  return part_words().count(w) || in(w, kOtherWords) || in(w, kHelperWords) || in(w, kEndWords) ||
         in(w, kNotBodyWords);
}

// `word` as dictionary words, fewest first (a side letter only at either
// end), or nothing when it does not split.
std::optional<std::vector<std::string>> segment(const std::string& word) {
  const std::size_t n = word.size();
  std::vector<std::optional<std::vector<std::string>>> best(n + 1);
  best[0] = std::vector<std::string>{};
  for (std::size_t end = 1; end <= n; ++end)
    for (std::size_t start = 0; start < end; ++start) {
      if (!best[start]) continue;
      const std::string piece = word.substr(start, end - start);
      const bool side_letter = piece == "l" || piece == "r";
      if (!known(piece) || (side_letter && start != 0 && end != n)) continue;
      if (!best[end] || best[end]->size() > best[start]->size() + 1) {
        best[end] = *best[start];
        best[end]->push_back(piece);
      }
    }
  return best[n];
}

bool any_of(const std::vector<std::string>& words, Words set) {
  return std::any_of(words.begin(), words.end(), [&](const std::string& w) { return in(w, set); });
}

// The part a word names, given the word before it and the side.
BodyPart part_of(const std::string& word, const std::string& before, Side side) {
  if (word == "arm") return before == "lower" || before == "fore" ? BodyPart::ForeArm : BodyPart::UpperArm;
  if (word == "leg") return before == "upper" || before == "up" ? BodyPart::Thigh : BodyPart::Shin;
  if (word == "hip") return side == Side::Centre ? BodyPart::Pelvis : BodyPart::Thigh;  // Kinect's HipLeft is the thigh
  const auto it = part_words().find(word);
  return it == part_words().end() ? BodyPart::Unknown : it->second;
}

bool is_torso(BodyPart p) { return p == BodyPart::Spine || p == BodyPart::Pelvis; }

}  // namespace

std::vector<std::string> joint_name_words(std::string_view name) {
  if (const auto cut = name.find_last_of(":|"); cut != std::string_view::npos) name.remove_prefix(cut + 1);
  std::vector<std::string> out;
  for (const std::string& w : split_words(name)) {
    const auto pieces = known(w) || is_digit(w[0]) ? std::nullopt : segment(w);
    if (pieces)
      out.insert(out.end(), pieces->begin(), pieces->end());
    else
      out.push_back(w);
  }
  return out;
}

JointMeaning read_joint_name(std::string_view name) {
  const std::vector<std::string> words = joint_name_words(name);
  JointMeaning m;
  for (const std::string& w : words)
    if (m.side == Side::Centre && (w == "l" || w == "left")) m.side = Side::Left;
    else if (m.side == Side::Centre && (w == "r" || w == "right")) m.side = Side::Right;
  m.helper = any_of(words, kHelperWords);
  const bool head_top = std::find(words.begin(), words.end(), "head") != words.end() &&
                        std::find(words.begin(), words.end(), "top") != words.end();
  m.end = any_of(words, kEndWords) || head_top;
  if (any_of(words, kNotBodyWords)) return m;  // whatever else it says ("JawRoot")
  // The last part word names the joint ("HandThumb1" a thumb, "ForearmTwist" a forearm), but a torso word
  // outweighs a finger's ("SpineMid").
  const bool torso = std::any_of(words.begin(), words.end(), [&](const std::string& w) {
    return is_torso(part_of(w, "", m.side));
  });
  for (std::size_t i = 0; i < words.size(); ++i) {
    const BodyPart p = part_of(words[i], i > 0 ? words[i - 1] : "", m.side);
    if (p == BodyPart::Unknown || (torso && p == BodyPart::MiddleFinger)) continue;
    m.part = p;
    const std::string before = i > 0 ? words[i - 1] : "";
    const bool modified = (words[i] == "arm" || words[i] == "leg") &&
                          (before == "upper" || before == "up" || before == "lower" || before == "fore");
    m.word = modified ? before + words[i] : words[i];
  }
  return m;
}

std::string_view part_name(BodyPart part) {
  switch (part) {
    case BodyPart::Unknown: return "unknown";
    case BodyPart::Pelvis: return "pelvis";
    case BodyPart::Spine: return "spine";
    case BodyPart::Neck: return "neck";
    case BodyPart::Head: return "head";
    case BodyPart::Clavicle: return "clavicle";
    case BodyPart::UpperArm: return "upper arm";
    case BodyPart::ForeArm: return "forearm";
    case BodyPart::Hand: return "hand";
    case BodyPart::Thumb: return "thumb";
    case BodyPart::MiddleFinger: return "middle finger";
    case BodyPart::Finger: return "finger";
    case BodyPart::Thigh: return "thigh";
    case BodyPart::Shin: return "shin";
    case BodyPart::Foot: return "foot";
    case BodyPart::Toe: return "toe";
  }
  return "unknown";
}

}  // namespace chor
