// Augmenting a couple corpus (motion/augment.hpp on couple clips): mirroring
// swaps left and right in both bodies about one plane, a turn turns both
// about one axis, tempo plays both to one clock, swap lets either partner
// lead; validation stays the recordings.
#include <cmath>

#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

#include "common/errors.hpp"
#include "motion/augment.hpp"
#include "motion/corpus.hpp"
#include "motion/couple_clip.hpp"
#include "motion/couple_import.hpp"
#include "test_util.hpp"

namespace chor {
namespace {

constexpr std::size_t kBody = 25, kHandLeft = 7, kHandRight = 11;

ImportOptions salsa_options() {
  ImportOptions o;
  o.fps_in = {parse_fps_override("60")};
  return o;
}

// Three real takes, 10 s each, one of them held out.
const Corpus& couple_corpus() {
  static const Corpus corpus = [] {
    std::vector<Clip> clips;
    for (const auto& [a, b] : {std::pair{"01", "16"}, std::pair{"02", "17"}, std::pair{"03", "18"}}) {
      const std::string folder = test::shared_data("cmu-dance/salsa").string() + "/";
      const Clip c = import_couple({folder + a + ".bvh", folder + b + ".bvh"}, salsa_options(),
                                   std::string("salsa/") + a + "+" + b);
      clips.push_back(slice_frames(c, 150, 450));
    }
    return build_corpus(std::move(clips), {.val_fraction = 0.3, .mode = "clips", .seed = 1}, "kinect25-couple");
  }();
  return corpus;
}

const CorpusClip& first_train(const Corpus& c) {
  for (const CorpusClip& cc : c.clips)
    if (cc.split == Split::Train) return cc;
  throw std::logic_error("no training clip");
}

// The augmented corpus's clip named `name`.
const CorpusClip& named(const Corpus& c, const std::string& name) {
  for (const CorpusClip& cc : c.clips)
    if (cc.clip.name == name) return cc;
  ADD_FAILURE() << "no clip " << name;
  return c.clips.front();
}

// The originals, validation above all, come through unchanged.
void expect_originals_kept(const Corpus& augmented, const Corpus& corpus) {
  ASSERT_GE(augmented.clips.size(), corpus.clips.size());
  EXPECT_EQ(augmented.clip_count(Split::Validation), corpus.clip_count(Split::Validation));
  for (std::size_t i = 0; i < corpus.clips.size(); ++i) {
    EXPECT_EQ(augmented.clips[i].clip.name, corpus.clips[i].clip.name);
    EXPECT_EQ(augmented.clips[i].clip.positions, corpus.clips[i].clip.positions);
    EXPECT_EQ(augmented.clips[i].split, corpus.clips[i].split);
  }
  for (std::size_t i = corpus.clips.size(); i < augmented.clips.size(); ++i)
    EXPECT_EQ(augmented.clips[i].split, Split::Train) << augmented.clips[i].clip.name;
}

TEST(CoupleAugment, TheCorpusHoldsOutAWholeTake) {
  const Corpus& c = couple_corpus();
  EXPECT_EQ(c.split_mode, "clips");
  EXPECT_EQ(c.clip_count(Split::Validation), 1u);
  EXPECT_EQ(c.normalization.mean.size(), 150u);
  try {
    build_corpus({c.clips[0].clip, c.clips[1].clip}, {.val_fraction = 0.3, .mode = "chunks"}, "x");
    FAIL() << "a couple corpus split by chunks";
  } catch (const ParameterError& e) {
    EXPECT_NE(std::string(e.what()).find("--split chunks: a couple corpus holds out whole takes"), std::string::npos)
        << e.what();
  }
}

TEST(CoupleAugment, MirrorMapsPairJointsWithinEachBody) {
  const Skeleton s = couple_skeleton(kinect25_skeleton());
  const MirrorMap map = mirror_map(s);
  EXPECT_EQ(map.partner[kHandLeft], static_cast<int>(kHandRight));
  EXPECT_EQ(map.partner[kBody + kHandLeft], static_cast<int>(kBody + kHandRight));
  EXPECT_EQ(map.partner[0], 0);
  EXPECT_EQ(map.partner[kBody], static_cast<int>(kBody));
  // A native CMU couple's prefixed names (lFoot, LeftUpLeg's kind) pair too.
  const Clip cmu = read_motion_file(test::shared_data("cmu-dance/salsa/01.bvh"), salsa_options());
  const Skeleton native = couple_skeleton(cmu.skeleton);
  const MirrorMap cmu_map = mirror_map(native);
  const std::size_t l_foot = *native.find("B:lFoot"), r_foot = *native.find("B:rFoot");
  EXPECT_EQ(cmu_map.partner[l_foot], static_cast<int>(r_foot));
  Skeleton mixamo;
  mixamo.names = {"mixamorig:Hips", "mixamorig:LeftUpLeg", "mixamorig:RightUpLeg"};
  mixamo.parents = {-1, 0, 0};
  EXPECT_EQ(mirror_map(mixamo).partner, (std::vector<int>{0, 2, 1}));
}

TEST(CoupleAugment, MirroringReflectsBothBodiesThroughOnePlane) {
  const Corpus& corpus = couple_corpus();
  const Corpus aug = augment_corpus(corpus, parse_augment("mirror"), 3);
  expect_originals_kept(aug, corpus);
  const CorpusClip& original = first_train(corpus);
  const Clip& mirrored = named(aug, original.clip.name + "~mirror").clip;
  const MirrorMap map = mirror_map(original.clip.skeleton);
  const float* first = original.clip.frame(0);
  const double plane2 = 2.0 * first[0];  // 2 x0: A's root in the first frame
  for (std::size_t t = 0; t < original.clip.frames(); t += 37) {
    for (std::size_t j = 0; j < 2 * kBody; ++j) {
      const float* m = mirrored.frame(t) + j * 3;
      const float* o = original.clip.frame(t) + map.partner[j] * 3;
      ASSERT_NEAR(m[0] + o[0], plane2, 1e-4) << "one plane for both bodies, joint " << j << " frame " << t;
      ASSERT_NEAR(m[2], o[2], 1e-6);
    }
    // Distances between the bodies survive; A's left hand to B's right is the original's right to left.
    EXPECT_NEAR(joint_distance(mirrored, t, 0, kBody), joint_distance(original.clip, t, 0, kBody), 1e-5);
    EXPECT_NEAR(joint_distance(mirrored, t, kHandLeft, kBody + kHandRight),
                joint_distance(original.clip, t, kHandRight, kBody + kHandLeft), 1e-5);
  }
}

TEST(CoupleAugment, YawAndTempoMoveBothBodiesAlike) {
  const Corpus& corpus = couple_corpus();
  AugmentOptions options = parse_augment("yaw");
  const Corpus turned = augment_corpus(corpus, options, 5);
  expect_originals_kept(turned, corpus);
  const CorpusClip& original = first_train(corpus);
  const Clip& copy = turned.clips[corpus.clips.size()].clip;  // the first training clip's only copy
  ASSERT_EQ(copy.name.substr(0, original.clip.name.size() + 4), original.clip.name + "~yaw");
  for (std::size_t t = 0; t < copy.frames(); t += 41)
    for (std::size_t j = kBody; j < 2 * kBody; j += 6)
      EXPECT_NEAR(joint_distance(copy, t, 0, j), joint_distance(original.clip, t, 0, j), 1e-4);
  const Corpus faster = augment_corpus(corpus, parse_augment("tempo"), 5);
  const Clip& quick = named(faster, original.clip.name + "~t1.1").clip;
  for (int d = 0; d < 2; ++d) {
    const Clip alone = change_tempo(dancer_of(original.clip, d), 1.1);
    const Clip together = dancer_of(quick, d);
    ASSERT_EQ(together.frames(), alone.frames());
    for (std::size_t i = 0; i < alone.positions.size(); ++i)
      ASSERT_NEAR(together.positions[i], alone.positions[i], 1e-6) << "dancer " << d;
  }
}

TEST(CoupleAugment, SwapGivesEveryTrainingTakeTheOtherLeader) {
  const Corpus& corpus = couple_corpus();
  const std::size_t train = corpus.clip_count(Split::Train);
  const Corpus aug = augment_corpus(corpus, parse_augment("swap"), 3);
  expect_originals_kept(aug, corpus);
  EXPECT_EQ(aug.clip_count(Split::Train), 2 * train);
  for (const CorpusClip& cc : corpus.clips) {
    if (cc.split != Split::Train) continue;
    const Clip& swapped = named(aug, cc.clip.name + "~swap").clip;
    EXPECT_EQ(dancer_of(swapped, 0).positions, dancer_of(cc.clip, 1).positions);
    EXPECT_EQ(dancer_of(swapped, 1).positions, dancer_of(cc.clip, 0).positions);
    EXPECT_NEAR(joint_distance(swapped, 100, 0, kBody), joint_distance(cc.clip, 100, 0, kBody), 1e-6);
  }
  // With mirroring: each take, mirrored, swapped, and both.
  const Corpus both = augment_corpus(corpus, parse_augment("mirror,swap"), 3);
  expect_originals_kept(both, corpus);
  EXPECT_EQ(both.clip_count(Split::Train), 4 * train);
  named(both, first_train(corpus).clip.name + "~swap~mirror");
  // The validation takes have no copies.
  for (const CorpusClip& cc : both.clips) {
    if (cc.split == Split::Validation) {
      EXPECT_EQ(cc.clip.name.find('~'), std::string::npos) << cc.clip.name;
    }
  }
}

TEST(CoupleAugment, SwapNeedsACoupleCorpusAndIsAWordOfTheConfig) {
  Corpus single;
  single.skeleton_name = "kinect25";
  single.skeleton = kinect25_skeleton();
  try {
    augment_corpus(single, parse_augment("swap"), 1);
    FAIL() << "swapped the dancers of a one-body corpus";
  } catch (const ParameterError& e) {
    EXPECT_NE(std::string(e.what()).find("needs a couple corpus"), std::string::npos) << e.what();
  }
  const AugmentOptions o = parse_augment("swap,mirror");
  EXPECT_TRUE(o.swap_dancers);
  EXPECT_EQ(augment_words(o), "mirror,swap");
  const nlohmann::json j = augment_to_json(o);
  EXPECT_EQ(j.at("transforms"), nlohmann::json({"mirror", "swap"}));
  EXPECT_TRUE(augment_from_json(j, "config.json").swap_dancers);
  EXPECT_FALSE(parse_augment("mirror").swap_dancers);
}

}  // namespace
}  // namespace chor
