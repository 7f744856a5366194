#include "motion/joint_names.hpp"

#include <algorithm>
#include <cctype>
#include <map>
#include <optional>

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

// Words the glued forms are split by ("leftupleg", "upperarml", "lshldr").
const std::vector<std::string_view>& dictionary() {
  static const std::vector<std::string_view> words = {
      "left",   "right",  "upper",  "up",      "lower",    "fore",   "arm",    "leg",    "thigh",    "calf",
      "shin",   "knee",   "foot",   "ankle",   "toe",      "toes",   "ball",   "base",   "clavicle", "collar",
      "shoulder", "shldr", "elbow", "hand",    "wrist",    "pelvis", "hip",    "hips",   "root",     "spine",
      "waist",  "abdomen", "chest", "torso",   "ribs",     "neck",   "head",   "twist",  "roll",     "share",
      "bone",   "bend",   "helper", "bulge",   "end",      "nub",    "tip",    "top",    "index",    "middle",
      "mid",    "ring",   "pinky",  "little",  "thumb",    "finger", "eye",    "jaw",    "femur",    "tibia",
      "heel",   "belly",  "lumbar", "thorax",  "metatarsals"};
  return words;
}

bool known(std::string_view w) {
  const auto& d = dictionary();
  return w == "l" || w == "r" || std::find(d.begin(), d.end(), w) != d.end();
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

bool any_of(const std::vector<std::string>& words, std::initializer_list<std::string_view> set) {
  return std::any_of(words.begin(), words.end(),
                     [&](const std::string& w) { return std::find(set.begin(), set.end(), w) != set.end(); });
}

// The part a word names on its own, given the word before it and the side.
BodyPart part_of(const std::string& word, const std::string& before, Side side) {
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
      {"finger", BodyPart::Finger}};
  if (word == "arm") return before == "lower" || before == "fore" ? BodyPart::ForeArm : BodyPart::UpperArm;
  if (word == "leg") return before == "upper" || before == "up" ? BodyPart::Thigh : BodyPart::Shin;
  if (word == "hip") return side == Side::Centre ? BodyPart::Pelvis : BodyPart::Thigh;  // Kinect's HipLeft is the thigh
  const auto it = parts.find(word);
  return it == parts.end() ? BodyPart::Unknown : it->second;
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
  m.helper = any_of(words, {"twist", "roll", "share", "helper", "bulge", "ik", "pole", "target", "ctrl", "control",
                            "mch", "adj", "sec", "corrective", "aux", "fix", "offset"});
  m.end = any_of(words, {"end", "nub", "tip", "site"}) || (any_of(words, {"head"}) && any_of(words, {"top"}));
  // Parts of the face, hair, clothes and props are no body joint, whatever else they say ("JawRoot").
  if (any_of(words, {"jaw", "eye", "tongue", "teeth", "facial", "face", "hair", "breast", "bust", "skirt", "cloth",
                     "weapon", "prop", "camera", "light", "nose", "lip", "brow", "cheek", "ear"}))
    return m;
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
