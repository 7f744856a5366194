#include "motion/augment.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>
#include <random>
#include <stdexcept>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include "common/errors.hpp"
#include "motion/clip_store.hpp"
#include "motion/coordinates.hpp"
#include "motion/couple_clip.hpp"
#include "motion/resample.hpp"

namespace chor {

namespace {

// ---------------------------------------------------------------- pairing by name

bool is_capital(std::string_view s, std::size_t at) { return at < s.size() && s[at] >= 'A' && s[at] <= 'Z'; }

// The name with prefix `from` replaced by `to`, if it has that prefix (and
// a capital after it, where `capital`).
std::optional<std::string> swap_prefix(std::string_view name, std::string_view from, std::string_view to,
                                       bool capital) {
  if (!name.starts_with(from) || (capital && !is_capital(name, from.size()))) return std::nullopt;
  return std::string(to) + std::string(name.substr(from.size()));
}

// The same for a suffix of the name's stem (the name less any "_End": BVH End Sites).
std::optional<std::string> swap_suffix(std::string_view name, std::string_view from, std::string_view to) {
  std::string_view stem = name;
  while (stem.ends_with("_End")) stem.remove_suffix(4);
  if (!stem.ends_with(from)) return std::nullopt;
  const std::string_view head = stem.substr(0, stem.size() - from.size());
  return std::string(head) + std::string(to) + std::string(name.substr(stem.size()));
}

// The same joint on the other side, or nothing for a centre joint (see
// mirror_map in the header for the rules). Each rule swaps both ways, so the
// partner's partner is the name itself.
std::optional<std::string> other_side(std::string_view name) {
  // A namespace ("A:" of a couple's dancer, "mixamorig:") stays; the rules read the rest.
  if (const std::size_t colon = name.rfind(':'); colon != std::string_view::npos) {
    const std::optional<std::string> side = other_side(name.substr(colon + 1));
    if (!side) return std::nullopt;
    return std::string(name.substr(0, colon + 1)) + *side;
  }
  for (const auto& [a, b] : {std::pair{"Left", "Right"}, std::pair{"Right", "Left"}})
    if (auto s = swap_suffix(name, a, b)) return s;
  struct Prefix {
    std::string_view a, b;
    bool capital;
  };
  // "left" before "l": leftEye is not l + "eftEye".
  for (const Prefix& p : {Prefix{"Left", "Right", false}, Prefix{"Right", "Left", false}, Prefix{"left", "right", true},
                          Prefix{"right", "left", true}, Prefix{"l", "r", true}, Prefix{"r", "l", true}})
    if (auto s = swap_prefix(name, p.a, p.b, p.capital)) return s;
  return std::nullopt;
}

// What is wrong with a pairing for `skeleton`, or "" when nothing: a mirror
// image must put every bone on a bone, so that bone lengths carry over.
std::string pairing_problem(const Skeleton& s, const std::vector<int>& partner) {
  for (std::size_t j = 0; j < s.size(); ++j) {
    const int p = s.parents[j], m = partner[j];
    if (p < 0 && m != static_cast<int>(j))
      return fmt::format("the root '{}' must mirror to itself, not to '{}'", s.names[j], s.names[m]);
    if (p >= 0 && s.parents[m] != partner[p])
      return fmt::format("'{}' (a child of '{}') mirrors to '{}', a child of '{}', not of '{}''s mirror '{}'",
                         s.names[j], s.names[p], s.names[m], s.parents[m] < 0 ? "nothing" : s.names[s.parents[m]],
                         s.names[p], s.names[partner[p]]);
  }
  return "";
}

// ---------------------------------------------------------------- copies of a corpus

// One combination of transformations of augment_corpus.
struct Variant {
  bool swap = false;
  bool mirror = false;
  double tempo = 1;
};

// Unswapped first: their indices, which their yaws are drawn from, are those
// they had before swap existed.
std::vector<Variant> variants_of(const AugmentOptions& o) {
  std::vector<double> tempi = {1.0};
  tempi.insert(tempi.end(), o.tempo.begin(), o.tempo.end());
  std::vector<Variant> out;
  for (const bool swap : {false, true}) {
    if (swap && !o.swap_dancers) continue;
    for (const bool mirror : {false, true}) {
      if (mirror && !o.mirror) continue;
      for (const double t : tempi)
        if (swap || mirror || t != 1.0 || o.yaw) out.push_back({swap, mirror, t});  // the unchanged one only turned
    }
  }
  return out;
}

// The yaw of copy `copy` of clip `clip`: from (seed, clip, copy) alone, so
// that it does not depend on what else is augmented, and every rank of a
// job, and a resumed run, draws the same. Built from the raw 64-bit draw,
// not std::uniform_real_distribution, whose algorithm the standard leaves open.
double yaw_of(std::uint64_t seed, std::size_t clip, std::size_t copy) {
  std::seed_seq seq{static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32),
                    static_cast<std::uint32_t>(clip), static_cast<std::uint32_t>(copy), 0x796177u /* "yaw" */};
  std::mt19937_64 rng(seq);
  return static_cast<double>(rng() >> 11) * 0x1.0p-53 * 2 * std::numbers::pi;
}

// The transforms' words, in the order --augment and config.json list them.
std::vector<std::string> transform_words(const AugmentOptions& o) {
  std::vector<std::string> words;
  if (o.mirror) words.emplace_back("mirror");
  if (o.yaw) words.emplace_back("yaw");
  if (!o.tempo.empty()) words.emplace_back("tempo");
  if (o.swap_dancers) words.emplace_back("swap");
  return words;
}

// The flag a transform's word sets (tempo: `tempo`, whose factors come
// later), or null for a word that names none.
bool* transform_flag(std::string_view word, AugmentOptions& o, bool& tempo) {
  if (word == "mirror") return &o.mirror;
  if (word == "yaw") return &o.yaw;
  if (word == "tempo") return &tempo;
  if (word == "swap") return &o.swap_dancers;
  return nullptr;
}

}  // namespace

// ---------------------------------------------------------------- mirror maps

MirrorMap mirror_map(const Skeleton& skeleton) {
  MirrorMap map;
  for (std::size_t j = 0; j < skeleton.size(); ++j) {
    const std::optional<std::string> other = other_side(skeleton.names[j]);
    if (!other) {
      map.partner.push_back(static_cast<int>(j));
      continue;
    }
    const auto found = skeleton.find(*other);
    if (!found)
      throw ParameterError(fmt::format("mirroring: joint '{}' is on one side but the skeleton has no '{}' to mirror "
                                       "it to (give --mirror-map FILE.json)",
                                       skeleton.names[j], *other));
    map.partner.push_back(static_cast<int>(*found));
  }
  if (const std::string problem = pairing_problem(skeleton, map.partner); !problem.empty())
    throw ParameterError(fmt::format("mirroring by joint names: {} (give --mirror-map FILE.json)", problem));
  return map;
}

MirrorMap parse_mirror_map(const nlohmann::json& j, const std::string& file, const Skeleton& skeleton) {
  if (!j.is_object()) throw InputError(file, 0, "", "a mirror map is a JSON object {\"HandLeft\": \"HandRight\", ...}");
  std::vector<int> partner(skeleton.size(), -1);  // -1: not named yet
  auto joint = [&](const std::string& key, const std::string& name) {
    const auto found = skeleton.find(name);
    if (!found) throw InputError(file, 0, key, fmt::format("no joint named '{}' in the skeleton", name));
    return static_cast<int>(*found);
  };
  auto pair = [&](const std::string& key, int a, int b) {
    if (partner[a] != -1 && partner[a] != b)
      throw InputError(file, 0, key,
                       fmt::format("pairs '{}' with '{}', but '{}' is already paired with '{}': a mirror map pairs "
                                   "joints (A -> B and B -> A)",
                                   skeleton.names[a], skeleton.names[b], skeleton.names[a],
                                   skeleton.names[partner[a]]));
    partner[a] = b;
  };
  for (const auto& [key, value] : j.items()) {
    if (!value.is_string()) throw InputError(file, 0, key, "must be the name of a joint");
    const int a = joint(key, key), b = joint(key, value.get<std::string>());
    pair(key, a, b);
    pair(key, b, a);
  }
  for (std::size_t i = 0; i < partner.size(); ++i)
    if (partner[i] == -1) partner[i] = static_cast<int>(i);  // not named: a centre joint
  if (const std::string problem = pairing_problem(skeleton, partner); !problem.empty())
    throw InputError(file, 0, "", problem);
  return {partner};
}

MirrorMap mirror_map_from_json(const std::filesystem::path& file, const Skeleton& skeleton) {
  return parse_mirror_map(read_json_file(file), file.string(), skeleton);
}

// ---------------------------------------------------------------- transformations

Clip mirror_clip(const Clip& clip, const MirrorMap& map) {
  clip.validate();
  const std::size_t J = clip.joints();
  if (map.partner.size() != J) throw std::logic_error("mirror_clip: the map is for another skeleton");
  Clip out = clip;
  // The plane through the first frame's root: x -> 2 x0 - x. The root is a
  // centre joint, so x0 is the same in the mirror image and mirroring twice
  // is the identity up to float rounding.
  const double x0 = clip.frames() ? clip.frame(0)[root_joint(clip.skeleton) * 3] : 0.0;
  for (std::size_t t = 0; t < clip.frames(); ++t) {
    const float* in = clip.frame(t);
    float* o = out.frame(t);
    for (std::size_t j = 0; j < J; ++j) {
      const float* src = in + static_cast<std::size_t>(map.partner[j]) * 3;
      o[j * 3 + 0] = static_cast<float>(2 * x0 - src[0]);
      o[j * 3 + 1] = src[1];
      o[j * 3 + 2] = src[2];
    }
  }
  for (std::size_t t = 0; t < clip.frames() && !clip.confidence.empty(); ++t)
    for (std::size_t j = 0; j < J; ++j) out.confidence[t * J + j] = clip.confidence[t * J + map.partner[j]];
  // Offsets are directions from the parent (the root's: where the rest pose
  // stands), not places in this clip's room: mirrored through x = 0.
  for (std::size_t j = 0; j < clip.skeleton.rest_offsets.size(); ++j) {
    const Vec3& r = clip.skeleton.rest_offsets[map.partner[j]];
    out.skeleton.rest_offsets[j] = {-r[0], r[1], r[2]};
  }
  return out;
}

Clip rotate_about_vertical(const Clip& clip, double radians) {
  clip.validate();
  Clip out = clip;
  if (clip.frames() == 0) return out;
  // R_y = [c 0 s; 0 1 0; -s 0 c], about the first frame's root.
  const double c = std::cos(radians), s = std::sin(radians);
  const float* root = clip.frame(0) + root_joint(clip.skeleton) * 3;
  const double x0 = root[0], z0 = root[2];
  for (std::size_t i = 0; i < clip.positions.size(); i += 3) {
    const double dx = clip.positions[i] - x0, dz = clip.positions[i + 2] - z0;
    out.positions[i] = static_cast<float>(x0 + c * dx + s * dz);
    out.positions[i + 2] = static_cast<float>(z0 - s * dx + c * dz);
  }
  for (Vec3& r : out.skeleton.rest_offsets) r = {c * r[0] + s * r[2], r[1], -s * r[0] + c * r[2]};
  return out;
}

Clip change_tempo(const Clip& clip, double factor) {
  if (!(factor >= 0.25 && factor <= 4))
    throw ParameterError(fmt::format("tempo factor {} must be between 0.25 and 4", factor));
  // Frame k of the copy is the original at time k * factor / fps: the clip
  // read as if recorded at fps * factor, resampled back to fps.
  Clip as_if = clip;
  as_if.fps = clip.fps * factor;
  Clip out = resample(as_if, clip.fps);
  out.fps = clip.fps;  // exactly, whatever rounding fps * factor / factor did
  return out;
}

// ---------------------------------------------------------------- corpora

std::vector<double> default_tempo_factors() { return {0.9, 1.1}; }

void AugmentOptions::validate() const {
  for (const double t : tempo)
    if (!(t >= 0.25 && t <= 4) || t == 1.0)
      throw ParameterError(fmt::format("augment: tempo factor {} must be between 0.25 and 4, and not 1", t));
  if (!mirror_map.empty() && !mirror) throw ParameterError("--mirror-map: only with --augment mirror");
}

AugmentOptions parse_augment(std::string_view words, std::string_view flag) {
  AugmentOptions o;
  bool none = false, tempo = false;
  std::size_t count = 0;
  for (std::size_t begin = 0; begin <= words.size(); ++count) {
    const std::size_t end = std::min(words.find(',', begin), words.size());
    std::string_view w = words.substr(begin, end - begin);
    while (!w.empty() && w.front() == ' ') w.remove_prefix(1);
    while (!w.empty() && w.back() == ' ') w.remove_suffix(1);
    begin = end + 1;
    bool* seen = w == "none" ? &none : transform_flag(w, o, tempo);
    if (!seen)
      throw ParameterError(
          fmt::format("{}: '{}' is not one of mirror, yaw, tempo, swap (comma-separated) or none", flag, w));
    if (*seen) throw ParameterError(fmt::format("{}: '{}' is given twice", flag, w));
    *seen = true;
  }
  if (none && count > 1) throw ParameterError(fmt::format("{}: 'none' does not combine with other words", flag));
  if (tempo) o.tempo = default_tempo_factors();
  return o;
}

std::string augment_words(const AugmentOptions& o) {
  const std::vector<std::string> words = transform_words(o);
  return words.empty() ? "none" : fmt::format("{}", fmt::join(words, ","));
}

nlohmann::json augment_to_json(const AugmentOptions& o) {
  return {{"transforms", transform_words(o)},
          {"tempo_factors", o.tempo},
          {"mirror_map", o.mirror_map.empty() ? nlohmann::json(nullptr) : nlohmann::json(o.mirror_map)}};
}

AugmentOptions augment_from_json(const nlohmann::json& j, const std::string& file) {
  auto bad = [&](const char* field, const std::string& what) {
    return InputError(file, 0, fmt::format("train.augment.{}", field), what);
  };
  if (!j.is_object()) throw InputError(file, 0, "train.augment", "must be an object {\"transforms\": [...], ...}");
  AugmentOptions o;
  const nlohmann::json transforms = j.value("transforms", nlohmann::json::array());
  if (!transforms.is_array()) throw bad("transforms", "must be a list of mirror, yaw, tempo, swap");
  bool tempo = false;
  for (const nlohmann::json& t : transforms) {
    const std::string word = t.is_string() ? t.get<std::string>() : t.dump();
    bool* on = transform_flag(word, o, tempo);
    if (!on) throw bad("transforms", fmt::format("'{}' is not one of mirror, yaw, tempo, swap", word));
    *on = true;
  }
  const nlohmann::json factors = j.value("tempo_factors", nlohmann::json::array());
  if (!factors.is_array() || !std::all_of(factors.begin(), factors.end(), [](const auto& f) { return f.is_number(); }))
    throw bad("tempo_factors", "must be a list of numbers");
  if (tempo == factors.empty()) throw bad("tempo_factors", "must list the factors exactly when tempo is a transform");
  o.tempo = factors.get<std::vector<double>>();
  if (j.contains("mirror_map") && !j["mirror_map"].is_null()) {
    if (!j["mirror_map"].is_string()) throw bad("mirror_map", "must be a file name or null");
    o.mirror_map = j["mirror_map"].get<std::string>();
  }
  try {
    o.validate();
  } catch (const ParameterError& e) {
    throw InputError(file, 0, "train.augment", e.what());
  }
  return o;
}

Corpus augment_corpus(const Corpus& corpus, const AugmentOptions& options, std::uint64_t seed) {
  options.validate();
  if (options.swap_dancers && !is_couple(corpus.skeleton))
    throw ParameterError(fmt::format("augment swap (leader and follower swapped) needs a couple corpus (chor import "
                                     "--couples); this one is on '{}', one dancer of {} joints",
                                     corpus.skeleton_name, corpus.skeleton.size()));
  Corpus out = corpus;
  if (!options.any()) return out;
  MirrorMap map;
  if (options.mirror)
    map = options.mirror_map.empty() ? mirror_map(corpus.skeleton)
                                     : mirror_map_from_json(options.mirror_map, corpus.skeleton);
  const std::vector<Variant> variants = variants_of(options);
  for (std::size_t i = 0; i < corpus.clips.size(); ++i) {
    const CorpusClip& original = corpus.clips[i];
    if (original.split != Split::Train) continue;  // validation stays real
    for (std::size_t v = 0; v < variants.size(); ++v) {
      CorpusClip copy = original;
      std::string& name = copy.clip.name;
      if (variants[v].swap) {
        copy.clip = swap_dancers(copy.clip);
        name += "~swap";
      }
      if (variants[v].mirror) {
        copy.clip = mirror_clip(copy.clip, map);
        name += "~mirror";
      }
      if (variants[v].tempo != 1.0) {
        copy.clip = change_tempo(copy.clip, variants[v].tempo);
        name += fmt::format("~t{}", variants[v].tempo);
      }
      if (options.yaw) {
        const double yaw = yaw_of(seed, i, v);
        copy.clip = rotate_about_vertical(copy.clip, yaw);
        name += fmt::format("~yaw{}", std::lround(yaw * 180 / std::numbers::pi));
      }
      out.clips.push_back(std::move(copy));
    }
  }
  // The statistics the network normalizes by are those of what it trains on.
  out.normalization = compute_normalization(out);
  return out;
}

}  // namespace chor
