// Data augmentation: more training dance from the same recordings, by
// transformations a dance survives. Mirroring left-right (the joints swapped
// with their partners), turning the dancer about the vertical (a dance has no
// front the model should learn), and playing it 10 % faster or slower
// (resampled in time through the anti-aliased resampler of resample.hpp).
// On a couple corpus (couple_clip.hpp) each transformation moves both bodies
// at once (one mirror plane, one vertical axis, one clock), and a fourth
// swaps who leads: the same take with dancers A and B exchanged.
//
// Every function is pure: a new clip or corpus, the input untouched. What a
// corpus gains (augment_corpus) is its training clips' copies only: the
// validation clips stay the recordings themselves, so validation measures
// real dance.
#pragma once
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "motion/clip.hpp"
#include "motion/corpus.hpp"
#include "motion/skeleton.hpp"

namespace chor {

// ---------------------------------------------------------------- mirror maps

// For each joint its left/right counterpart: partner[j] is the joint that j
// becomes in the mirror image (j itself for a centre joint). Always an
// involution (partner[partner[j]] == j) that maps bones onto bones
// (partner[parent[j]] == parent[partner[j]]) and the root onto itself.
struct MirrorMap {
  std::vector<int> partner;
};

// The pairing from the joint names. A name is on a side when it has
//   - a suffix Left / Right (Kinect25: HandLeft, HandTipRight),
//   - a prefix Left / Right (LeftUpLeg, RightHand_End),
//   - a prefix left / right before a capital (CMU: leftEye),
//   - a prefix l / r before a capital (CMU: lFoot, rShldr_End);
// its partner is the same name on the other side. Any other name is a
// centre joint. A namespace before the last ':' is kept and the rules read
// what follows it: a couple's "A:HandLeft" pairs with "A:HandRight" (never
// with B's), Mixamo's "mixamorig:LeftArm" with "mixamorig:RightArm". Throws
// ParameterError naming a side joint whose partner the skeleton lacks, or a
// pairing that does not map bones onto bones.
MirrorMap mirror_map(const Skeleton& skeleton);

// An explicit pairing from a JSON file {"HandLeft": "HandRight", ...}. One
// direction of a pair is enough (both may be given, and must agree); a joint
// mapped to itself, or not named, is a centre joint. Throws InputError(file,
// 0, key, ...) for a name the skeleton lacks, a map that is not pairs (A -> B
// but B -> C), or one that does not map bones onto bones.
MirrorMap mirror_map_from_json(const std::filesystem::path& file, const Skeleton& skeleton);
// The same from the file's JSON; `file` names it in errors.
MirrorMap parse_mirror_map(const nlohmann::json& j, const std::string& file, const Skeleton& skeleton);

// ---------------------------------------------------------------- transformations

// The mirror image through the vertical plane x = x0, x0 the root's X in the
// first frame (so the mirrored dancer starts where the original did, as a
// rotated one does), with every joint's positions and confidence moved to
// its partner. The skeleton's rest offsets are mirrored the same way (x
// negated, partners swapped), so the clip stays on its skeleton. Mirroring
// twice gives the clip back (to float rounding).
Clip mirror_clip(const Clip& clip, const MirrorMap& map);

// Turned by `radians` about the vertical (Y) axis through the first frame's
// root (counter-clockwise seen from above, right-handed: +X towards -Z),
// so that the dancer starts where it was. Rest offsets turn with it.
Clip rotate_about_vertical(const Clip& clip, double radians);

// Played `factor` times as fast: factor 1.1 is 10 % faster (about frames/1.1
// frames, every joint 1.1 x as fast), 0.9 is 10 % slower. The clip is
// resampled as if it had been recorded at fps * factor, back to its fps
// (motion/resample.hpp: band-limited, so a faster copy does not alias).
// Throws ParameterError unless 0.25 <= factor <= 4.
Clip change_tempo(const Clip& clip, double factor);

// ---------------------------------------------------------------- corpora

struct AugmentOptions {
  bool mirror = false;          // a mirrored copy of every combination
  bool yaw = false;             // every copy turned by its own random angle
  std::vector<double> tempo;    // a copy at each of these tempo factors (empty: none)
  std::string mirror_map;       // a JSON mirror map; empty: from the joint names
  bool swap_dancers = false;    // couples only: a copy of every combination with A and B swapped (either leads)

  bool any() const { return mirror || yaw || !tempo.empty() || swap_dancers; }
  // Throws ParameterError for a tempo factor out of range.
  void validate() const;
};

// The default tempo factors of `--augment tempo`: 10 % slower and faster.
std::vector<double> default_tempo_factors();

// "mirror,yaw,tempo,swap" (any subset, any order) or "none". Throws
// ParameterError naming `flag` and the word for an unknown or repeated word.
AugmentOptions parse_augment(std::string_view words, std::string_view flag = "--augment");
// The words back: "mirror,yaw,tempo,swap", or "none".
std::string augment_words(const AugmentOptions& options);

// As a run's config.json holds them (train.augment):
//   {"transforms": ["mirror", "yaw", "tempo", "swap"], "tempo_factors": [0.9, 1.1], "mirror_map": null | "FILE.json"}
// The factors are written out, so that a resumed run rebuilds the same
// copies whatever the defaults have become.
nlohmann::json augment_to_json(const AugmentOptions& options);
// Throws InputError(file, 0, "train.augment.FIELD", ...) for an unknown
// transform, a missing or bad field.
AugmentOptions augment_from_json(const nlohmann::json& j, const std::string& file);

// `corpus` with copies of its training clips appended (the clips it had stay
// first, in order, unchanged). Every combination of (swap or not) x (mirror
// or not) x (tempo 1 or each factor) except the unchanged one is a copy; with
// yaw, every copy is also turned about the vertical by its own angle, uniform
// in [0, 2 pi) and drawn from (seed, clip, copy) alone, and the unchanged
// combination is a copy too (turned). So mirror gives 2 x the training clips,
// tempo 3 x, mirror and tempo 6 x, all three 7 x; swap doubles any of these.
// The unswapped copies come first, in the order they had before swap existed,
// so their yaws are unchanged. Copies are named after their clip:
// "salsa/01+16~swap~mirror~t1.1~yaw137" (degrees). Validation clips are never
// copied. The normalization is recomputed on the augmented training frames.
// Throws ParameterError for swap on a corpus that is not a couple corpus.
Corpus augment_corpus(const Corpus& corpus, const AugmentOptions& options, std::uint64_t seed);

}  // namespace chor
