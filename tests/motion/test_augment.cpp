// Data augmentation (motion/augment.hpp): mirror maps from names and files,
// the three transformations on real dance, and a corpus's augmented copies.
#include <algorithm>
#include <cmath>
#include <numbers>
#include <set>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/errors.hpp"
#include "motion/augment.hpp"
#include "motion/bones.hpp"
#include "motion/bvh.hpp"
#include "motion/coordinates.hpp"
#include "motion/import.hpp"
#include "motion/kinect_csv.hpp"
#include "test_util.hpp"

namespace chor {
namespace {

// ---------------------------------------------------------------- fixtures

// 300 frames (10 s) of real salsa on Kinect25 at 30 fps.
const Clip& salsa_kinect() {
  static const Clip clip = [] {
    ImportOptions o;
    o.fps_in = {parse_fps_override("60")};
    const Clip whole = import_clip(test::shared_data("cmu-dance/salsa/01.bvh"), o);
    return slice_frames(whole, 300, 600);
  }();
  return clip;
}

// A Kinect v2 recording: it has tracking states, so mirroring must move them too.
const Clip& kinect_recording() {
  static const Clip clip = read_kinect_csv(test::shared_data("kinect-v2/Ges01_wavehand.csv"));
  return clip;
}

// The CMU skeleton itself (42 joints + End Sites), in its rest pose.
const Clip& cmu_rest() {
  static const Clip clip = read_bvh(test::shared_data("cmu-dance/standard.bvh"));
  return clip;
}

std::string partner_name(const Skeleton& s, const MirrorMap& m, const std::string& name) {
  const auto j = s.find(name);
  EXPECT_TRUE(j.has_value()) << name;
  return j ? s.names[m.partner[*j]] : "";
}

// Every joint's mean speed over the clip, averaged over the joints (m/s).
double mean_joint_speed(const Clip& c) {
  double sum = 0;
  for (std::size_t t = 1; t < c.frames(); ++t)
    for (std::size_t j = 0; j < c.joints(); ++j) sum += point_distance(c.frame(t) + j * 3, c.frame(t - 1) + j * 3);
  return sum * c.fps / static_cast<double>((c.frames() - 1) * c.joints());
}

// The largest difference, over frames and bones, between the bone lengths of
// `c` and those of `reference` in the same frame (of the joint `partner`
// names: a mirror image's left arm is the original's right).
double worst_bone_difference(const Clip& c, const Clip& reference, const std::vector<int>& partner) {
  EXPECT_EQ(c.frames(), reference.frames());
  double worst = 0;
  for (std::size_t t = 0; t < std::min(c.frames(), reference.frames()); ++t) {
    const std::vector<double> now = bone_lengths(c.skeleton, c.frame(t));
    const std::vector<double> was = bone_lengths(reference.skeleton, reference.frame(t));
    for (std::size_t j = 0; j < now.size(); ++j) worst = std::max(worst, std::abs(now[j] - was[partner[j]]));
  }
  return worst;
}

// The same for the clips' median bone lengths (clips of other lengths: tempo).
double median_bone_shift(const Clip& c, const Clip& reference, const std::vector<int>& partner) {
  const std::vector<double> now = median_bone_lengths(c), was = median_bone_lengths(reference);
  double worst = 0;
  for (std::size_t j = 0; j < now.size(); ++j) worst = std::max(worst, std::abs(now[j] - was[partner[j]]));
  return worst;
}

std::vector<int> identity_pairing(std::size_t n) {
  std::vector<int> p(n);
  for (std::size_t j = 0; j < n; ++j) p[j] = static_cast<int>(j);
  return p;
}

double largest_difference(const std::vector<float>& a, const std::vector<float>& b) {
  EXPECT_EQ(a.size(), b.size());
  double worst = 0;
  for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i) worst = std::max(worst, std::abs(double(a[i]) - b[i]));
  return worst;
}

// ---------------------------------------------------------------- mirror maps

TEST(Augment, MirrorMapPairsEveryKinect25Joint) {
  const Skeleton& k = kinect25_skeleton();
  const MirrorMap m = mirror_map(k);
  ASSERT_EQ(m.partner.size(), 25u);
  const std::vector<std::pair<std::string, std::string>> pairs = {
      {"ShoulderLeft", "ShoulderRight"}, {"ElbowLeft", "ElbowRight"}, {"WristLeft", "WristRight"},
      {"HandLeft", "HandRight"},         {"HipLeft", "HipRight"},     {"KneeLeft", "KneeRight"},
      {"AnkleLeft", "AnkleRight"},       {"FootLeft", "FootRight"},   {"HandTipLeft", "HandTipRight"},
      {"ThumbLeft", "ThumbRight"}};
  std::set<std::string> seen;
  for (const auto& [l, r] : pairs) {
    EXPECT_EQ(partner_name(k, m, l), r);
    EXPECT_EQ(partner_name(k, m, r), l);
    seen.insert({l, r});
  }
  for (const char* centre : {"SpineBase", "SpineMid", "Neck", "Head", "SpineShoulder"}) {
    EXPECT_EQ(partner_name(k, m, centre), centre);
    seen.insert(centre);
  }
  EXPECT_EQ(seen.size(), 25u) << "every joint is checked above";
}

TEST(Augment, MirrorMapPairsEveryCmuJointIncludingEndSites) {
  const Skeleton& s = cmu_rest().skeleton;
  const MirrorMap m = mirror_map(s);
  EXPECT_EQ(partner_name(s, m, "lFoot"), "rFoot");
  EXPECT_EQ(partner_name(s, m, "rShldr"), "lShldr");
  EXPECT_EQ(partner_name(s, m, "lButtock"), "rButtock");
  EXPECT_EQ(partner_name(s, m, "leftEye"), "rightEye");
  EXPECT_EQ(partner_name(s, m, "rightEye_End"), "leftEye_End");
  EXPECT_EQ(partner_name(s, m, "lThumb2_End"), "rThumb2_End");
  const std::set<std::string> centre = {"hip", "abdomen", "chest", "neck", "head"};
  std::size_t pairs = 0;
  for (std::size_t j = 0; j < s.size(); ++j) {
    const std::string& name = s.names[j];
    const std::string& other = s.names[m.partner[j]];
    if (centre.count(name)) {
      EXPECT_EQ(other, name);
      continue;
    }
    // Every other CMU joint is on a side: l.../r... or left.../right....
    EXPECT_NE(other, name) << name << " has no partner";
    EXPECT_EQ(m.partner[m.partner[j]], static_cast<int>(j)) << name;
    const bool left = name[0] == 'l';
    EXPECT_EQ(other[0], left ? 'r' : 'l') << name << " -> " << other;
    pairs += left;
  }
  EXPECT_GE(pairs, 20u) << "both arms, hands and legs";
}

TEST(Augment, MirrorMapReadsLeftRightPrefixes) {
  Skeleton s;
  s.names = {"Hips", "LeftUpLeg", "RightUpLeg", "LeftLeg", "RightLeg", "LeftLeg_End", "RightLeg_End"};
  s.parents = {-1, 0, 0, 1, 2, 3, 4};
  const MirrorMap m = mirror_map(s);
  EXPECT_EQ(m.partner, (std::vector<int>{0, 2, 1, 4, 3, 6, 5}));
}

TEST(Augment, SideJointWithoutPartnerIsNamed) {
  Skeleton s;
  s.names = {"Hips", "LeftHand", "Head"};
  s.parents = {-1, 0, 0};
  try {
    mirror_map(s);
    FAIL() << "LeftHand has no RightHand";
  } catch (const ParameterError& e) {
    EXPECT_NE(std::string(e.what()).find("'LeftHand'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("'RightHand'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("--mirror-map"), std::string::npos) << e.what();
  }
}

TEST(Augment, MirrorMapFromJsonAndItsErrors) {
  const Skeleton& k = kinect25_skeleton();
  test::TempDir tmp;
  // The ten pairs, given one way round (SpineBase -> itself is allowed too).
  const std::string full = R"({"ShoulderLeft": "ShoulderRight", "ElbowLeft": "ElbowRight", "WristLeft": "WristRight",
    "HandLeft": "HandRight", "HipLeft": "HipRight", "KneeLeft": "KneeRight", "AnkleLeft": "AnkleRight",
    "FootLeft": "FootRight", "HandTipRight": "HandTipLeft", "ThumbLeft": "ThumbRight", "SpineBase": "SpineBase"})";
  EXPECT_EQ(mirror_map_from_json(tmp.file("map.json", full), k).partner, mirror_map(k).partner);

  auto error_of = [&](const std::string& text) -> InputError {
    try {
      parse_mirror_map(nlohmann::json::parse(text), "map.json", k);
    } catch (const InputError& e) {
      return e;
    }
    ADD_FAILURE() << "accepted: " << text;
    return InputError("", 0, "", "");
  };
  const InputError missing = error_of(R"({"HandLeft": "HandRight", "PawLeft": "PawRight"})");
  EXPECT_EQ(missing.file(), "map.json");
  EXPECT_EQ(missing.field(), "PawLeft");
  EXPECT_NE(std::string(missing.what()).find("no joint named 'PawLeft' in the skeleton"), std::string::npos);
  const InputError missing_value = error_of(R"({"HandLeft": "PawRight"})");
  EXPECT_EQ(missing_value.field(), "HandLeft");
  EXPECT_NE(std::string(missing_value.what()).find("'PawRight'"), std::string::npos);
  // A -> B, B -> C is not a pairing.
  const InputError chain = error_of(R"({"HandLeft": "HandRight", "HandRight": "HandTipLeft"})");
  EXPECT_EQ(chain.field(), "HandRight");
  EXPECT_NE(std::string(chain.what()).find("pairs joints"), std::string::npos) << chain.what();
  // Pairs, but the hands would hang from the other side's wrists.
  const InputError bones = error_of(R"({"HandLeft": "HandRight"})");
  EXPECT_NE(std::string(bones.what()).find("WristLeft"), std::string::npos) << bones.what();
  EXPECT_THROW(parse_mirror_map(nlohmann::json::parse("[1, 2]"), "map.json", k), InputError);
  EXPECT_THROW(parse_mirror_map(nlohmann::json::parse(R"({"HandLeft": 3})"), "map.json", k), InputError);
  EXPECT_THROW(mirror_map_from_json(tmp.file("bad.json", "{oops"), k), InputError);
  EXPECT_THROW(mirror_map_from_json(tmp.path / "absent.json", k), InputError);
}

// ---------------------------------------------------------------- transformations

TEST(Augment, MirroringTwiceGivesTheClipBack) {
  for (const Clip* clip : {&salsa_kinect(), &kinect_recording()}) {
    const MirrorMap m = mirror_map(clip->skeleton);
    const Clip once = mirror_clip(*clip, m), twice = mirror_clip(once, m);
    EXPECT_GT(largest_difference(once.positions, clip->positions), 0.1) << "a mirror image is another dance";
    // x -> 2 x0 - x twice, each rounded to float: within a few ulps of metres.
    EXPECT_LE(largest_difference(twice.positions, clip->positions), 2e-6) << clip->name;
    EXPECT_EQ(twice.confidence, clip->confidence);
    EXPECT_EQ(twice.skeleton.rest_offsets, clip->skeleton.rest_offsets);
  }
  EXPECT_FALSE(kinect_recording().confidence.empty()) << "the recording has tracking states";
}

TEST(Augment, MirrorImageSwapsSidesThroughTheFirstFramesRoot) {
  const Clip& k = kinect_recording();
  const MirrorMap m = mirror_map(k.skeleton);
  const Clip mirrored = mirror_clip(k, m);
  const std::size_t J = k.joints(), left = *k.skeleton.find("HandLeft"), right = *k.skeleton.find("HandRight");
  const double x0 = k.frame(0)[root_joint(k.skeleton) * 3];
  for (std::size_t t = 0; t < k.frames(); t += 37) {
    EXPECT_FLOAT_EQ(mirrored.frame(t)[left * 3], static_cast<float>(2 * x0 - k.frame(t)[right * 3]));
    EXPECT_EQ(mirrored.frame(t)[left * 3 + 1], k.frame(t)[right * 3 + 1]);
    EXPECT_EQ(mirrored.frame(t)[left * 3 + 2], k.frame(t)[right * 3 + 2]);
    EXPECT_EQ(mirrored.confidence[t * J + left], k.confidence[t * J + right]);
  }
  // The root starts where it was.
  EXPECT_EQ(mirrored.frame(0)[0], k.frame(0)[0]);
}

TEST(Augment, MirroredAndRotatedClipsStayOnTheirSkeleton) {
  const Clip& c = salsa_kinect();
  const MirrorMap m = mirror_map(c.skeleton);
  const Clip mirrored = mirror_clip(c, m);
  EXPECT_LE(worst_bone_difference(mirrored, c, m.partner), 1e-5);
  ASSERT_FALSE(c.skeleton.rest_offsets.empty());
  for (std::size_t j = 0; j < c.joints(); ++j) {
    const Vec3 &a = mirrored.skeleton.rest_offsets[j], &b = c.skeleton.rest_offsets[m.partner[j]];
    EXPECT_EQ(a[0], -b[0]);
    EXPECT_EQ(a[1], b[1]);
    EXPECT_EQ(a[2], b[2]);
  }
  const Clip turned = rotate_about_vertical(c, 2.0);
  EXPECT_LE(worst_bone_difference(turned, c, identity_pairing(c.joints())), 1e-5);
  const int root = root_joint(c.skeleton);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(turned.frame(0)[root * 3 + k], c.frame(0)[root * 3 + k]);
  EXPECT_GT(largest_difference(turned.positions, c.positions), 0.1);
}

TEST(Augment, RotationTurnsAboutTheVerticalThroughTheRoot) {
  const Clip& c = salsa_kinect();
  const int root = root_joint(c.skeleton);
  const std::size_t hand = *c.skeleton.find("HandLeft");
  const Clip quarter = rotate_about_vertical(c, std::numbers::pi / 2);
  for (std::size_t t = 0; t < c.frames(); t += 50) {
    const float *p = c.frame(t), *q = quarter.frame(t), *r0 = c.frame(0) + root * 3;
    // R_y(90 deg): (dx, dy, dz) -> (dz, dy, -dx) about the first frame's root.
    EXPECT_NEAR(q[hand * 3 + 0] - r0[0], p[hand * 3 + 2] - r0[2], 1e-5);
    EXPECT_EQ(q[hand * 3 + 1], p[hand * 3 + 1]);
    EXPECT_NEAR(q[hand * 3 + 2] - r0[2], -(p[hand * 3 + 0] - r0[0]), 1e-5);
  }
  const Clip back = rotate_about_vertical(quarter, -std::numbers::pi / 2);
  EXPECT_LE(largest_difference(back.positions, c.positions), 1e-5);
}

TEST(Augment, TempoChangesFrameCountAndJointSpeed) {
  const Clip& c = salsa_kinect();
  const double speed = mean_joint_speed(c);
  for (const double factor : {1.1, 0.9}) {
    const Clip t = change_tempo(c, factor);
    EXPECT_EQ(t.fps, c.fps);
    EXPECT_NEAR(static_cast<double>(t.frames()), static_cast<double>(c.frames()) / factor, 1.0) << factor;
    EXPECT_NEAR(mean_joint_speed(t) / speed, factor, 0.02 * factor) << factor;
  }
  EXPECT_EQ(change_tempo(c, 1.0).positions, c.positions);
  EXPECT_THROW(change_tempo(c, 0), ParameterError);
  EXPECT_THROW(change_tempo(c, 5), ParameterError);
}

// ---------------------------------------------------------------- corpora

// Two real clips, each split into a training head and a validation tail.
Corpus small_corpus() {
  ImportOptions o;
  o.fps_in = {parse_fps_override("salsa=60")};
  std::vector<Clip> clips = {salsa_kinect(),
                             slice_frames(import_clip(test::shared_data("cmu-dance/indian/04.bvh"), o), 0, 400)};
  return build_corpus(std::move(clips), {.val_fraction = 0.2, .mode = "chunks", .seed = 1}, "kinect25");
}

TEST(Augment, CorpusGainsCopiesOfTrainingClipsOnly) {
  const Corpus corpus = small_corpus();
  ASSERT_EQ(corpus.clip_count(Split::Train), 2u);
  ASSERT_EQ(corpus.clip_count(Split::Validation), 2u);
  const AugmentOptions all = parse_augment("mirror,yaw,tempo");
  const Corpus aug = augment_corpus(corpus, all, 7);
  // (plain, mirrored) x (tempo 1, 0.9, 1.1), each turned, beside the original: 7 x.
  EXPECT_EQ(aug.clip_count(Split::Train), 14u);
  EXPECT_EQ(aug.clip_count(Split::Validation), 2u);
  const double ratio = static_cast<double>(aug.frames(Split::Train)) / static_cast<double>(corpus.frames(Split::Train));
  EXPECT_NEAR(ratio, 7.0, 0.05);
  // The corpus's own clips come first, unchanged; validation is never augmented.
  for (std::size_t i = 0; i < corpus.clips.size(); ++i) {
    EXPECT_EQ(aug.clips[i].clip.name, corpus.clips[i].clip.name);
    EXPECT_EQ(aug.clips[i].clip.positions, corpus.clips[i].clip.positions);
    EXPECT_EQ(aug.clips[i].split, corpus.clips[i].split);
  }
  std::set<std::string> names;
  for (std::size_t i = corpus.clips.size(); i < aug.clips.size(); ++i) {
    EXPECT_EQ(aug.clips[i].split, Split::Train);
    names.insert(aug.clips[i].clip.name.substr(0, aug.clips[i].clip.name.rfind("~yaw")));
  }
  const std::string& first = corpus.clips[0].clip.name;
  for (const char* suffix : {"", "~t0.9", "~t1.1", "~mirror", "~mirror~t0.9", "~mirror~t1.1"})
    EXPECT_TRUE(names.count(first + suffix)) << first + suffix;
  // Trained on, normalized by: the statistics are the augmented training frames'.
  EXPECT_EQ(aug.normalization.mean, compute_normalization(aug).mean);
  EXPECT_NE(aug.normalization.mean, corpus.normalization.mean);
}

TEST(Augment, CopiesAreFiniteAndKeepTheirBoneLengths) {
  const Corpus corpus = small_corpus();
  const Corpus aug = augment_corpus(corpus, parse_augment("mirror,yaw,tempo"), 7);
  const MirrorMap m = mirror_map(corpus.skeleton);
  double worst_rigid = 0, worst_tempo = 0;
  for (std::size_t i = corpus.clips.size(); i < aug.clips.size(); ++i) {
    const Clip& copy = aug.clips[i].clip;
    EXPECT_TRUE(std::all_of(copy.positions.begin(), copy.positions.end(), [](float v) { return std::isfinite(v); }));
    const std::string base = copy.name.substr(0, copy.name.find('~'));
    const auto original = std::find_if(corpus.clips.begin(), corpus.clips.end(),
                                       [&](const CorpusClip& c) { return c.clip.name == base; });
    ASSERT_NE(original, corpus.clips.end()) << copy.name;
    const std::vector<int>& pairing =
        copy.name.find("~mirror") != std::string::npos ? m.partner : identity_pairing(copy.joints());
    if (copy.name.find("~t") == std::string::npos)
      worst_rigid = std::max(worst_rigid, worst_bone_difference(copy, original->clip, pairing));
    else
      worst_tempo = std::max(worst_tempo, median_bone_shift(copy, original->clip, pairing));
  }
  // Mirroring and turning move every bone rigidly: float rounding only.
  EXPECT_LE(worst_rigid, 1e-5);
  // Resampling interpolates positions, not rotations, so a turning bone's
  // chord comes out a little short. The imported clips are not rigid either
  // (import's own resampling: 5.5 mm at the 99th percentile of frames), so
  // the copies' median lengths are compared: they moved by 0.35 mm at most
  // over the whole shared corpus's training clips, a third of this bound.
  EXPECT_LE(worst_tempo, 1e-3);
  EXPECT_GT(worst_tempo, 0.0) << "tempo copies really are resampled";
}

TEST(Augment, CopiesAreDrawnFromTheSeedAlone) {
  const Corpus corpus = small_corpus();
  const AugmentOptions yaw = parse_augment("yaw,mirror");
  const Corpus a = augment_corpus(corpus, yaw, 3), b = augment_corpus(corpus, yaw, 3);
  const Corpus c = augment_corpus(corpus, yaw, 4);
  ASSERT_EQ(a.clips.size(), b.clips.size());
  for (std::size_t i = 0; i < a.clips.size(); ++i) {
    EXPECT_EQ(a.clips[i].clip.name, b.clips[i].clip.name);
    EXPECT_EQ(a.clips[i].clip.positions, b.clips[i].clip.positions);
  }
  EXPECT_NE(a.clips.back().clip.positions, c.clips.back().clip.positions) << "another seed turns them otherwise";
  // mirror + yaw: the turned original and the turned mirror image of each clip.
  EXPECT_EQ(a.clip_count(Split::Train), 6u);
  EXPECT_EQ(augment_corpus(corpus, parse_augment("none"), 3).clips.size(), corpus.clips.size());
  EXPECT_EQ(augment_corpus(corpus, parse_augment("mirror"), 3).clip_count(Split::Train), 4u);
}

// ---------------------------------------------------------------- options

TEST(Augment, OptionWordsAndTheirErrors) {
  const AugmentOptions all = parse_augment("tempo, mirror,yaw");
  EXPECT_TRUE(all.mirror);
  EXPECT_TRUE(all.yaw);
  EXPECT_EQ(all.tempo, default_tempo_factors());
  EXPECT_EQ(augment_words(all), "mirror,yaw,tempo");
  EXPECT_FALSE(parse_augment("none").any());
  EXPECT_EQ(augment_words(parse_augment("none")), "none");
  for (const char* bad : {"mirror,flip", "", "mirror,,yaw", "mirror,mirror", "none,yaw"}) {
    try {
      parse_augment(bad, "--augment");
      ADD_FAILURE() << "accepted '" << bad << "'";
    } catch (const ParameterError& e) {
      EXPECT_NE(std::string(e.what()).find("--augment"), std::string::npos) << e.what();
    }
  }
  try {
    parse_augment("mirror,flip");
  } catch (const ParameterError& e) {
    EXPECT_NE(std::string(e.what()).find("'flip'"), std::string::npos) << e.what();
  }
  AugmentOptions map_alone;
  map_alone.mirror_map = "map.json";
  EXPECT_THROW(map_alone.validate(), ParameterError);
}

TEST(Augment, ConfigJsonRoundTripAndErrors) {
  AugmentOptions o = parse_augment("mirror,tempo");
  o.mirror_map = "pairs.json";
  const AugmentOptions back = augment_from_json(augment_to_json(o), "config.json");
  EXPECT_EQ(augment_to_json(back), augment_to_json(o));
  EXPECT_EQ(back.tempo, o.tempo);
  EXPECT_EQ(back.mirror_map, "pairs.json");
  auto field_of = [](const char* text) -> std::string {
    try {
      augment_from_json(nlohmann::json::parse(text), "config.json");
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), "config.json");
      return e.field();
    }
    ADD_FAILURE() << "accepted " << text;
    return "";
  };
  EXPECT_EQ(field_of(R"({"transforms": ["mirror", "flip"]})"), "train.augment.transforms");
  EXPECT_EQ(field_of(R"({"transforms": ["tempo"]})"), "train.augment.tempo_factors");
  EXPECT_EQ(field_of(R"({"transforms": ["tempo"], "tempo_factors": [0.1]})"), "train.augment");
  EXPECT_EQ(field_of(R"({"transforms": "mirror"})"), "train.augment.transforms");
  EXPECT_EQ(field_of(R"("mirror")"), "train.augment");
}

}  // namespace
}  // namespace chor
