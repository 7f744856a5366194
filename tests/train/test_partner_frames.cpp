// A partner model's frames (train/partner_frames.hpp): the follower's own
// frames beside its leader's next frame as it sees it, on real salsa couples.
#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "common/errors.hpp"
#include "motion/couple_clip.hpp"
#include "motion/import.hpp"
#include "model/partner_encoding.hpp"
#include "train/partner_frames.hpp"
#include "train/train_config.hpp"
#include "salsa_couples.hpp"

namespace chor::train {
namespace {

// Two real takes as couple clips: 01+16 for training, 02+17 held out.
const Corpus& couple_corpus() {
  static const Corpus corpus = test::salsa_couples({{"01", "16"}, {"02", "17"}}, 400, 0.4);
  return corpus;
}

TEST(PartnerFrames, RowsAreTheFollowerBesideItsLeadersNextFrame) {
  const Clip& couple = couple_corpus().clips[0].clip;
  const FrameCodec codec(Coordinates::RootRelative, kinect25_skeleton());
  const std::vector<float> rows = partner_rows(couple, codec, {}, "corpus");
  const std::size_t c = 75, k = 75, n = couple.frames();
  ASSERT_EQ(rows.size(), (n - 1) * (c + k));
  const Clip leader = dancer_of(couple, 0), follower = dancer_of(couple, 1);
  const std::vector<float> own = codec.encode_clip(follower);
  for (std::size_t t : {std::size_t{0}, std::size_t{57}, n - 2}) {
    const float* row = rows.data() + t * (c + k);
    for (std::size_t d = 0; d < c; ++d) EXPECT_EQ(row[d], own[t * c + d]);
    // The leader's hand at t+1, from the follower's root at t on the floor:
    // as far away, at its height, and on the side the follower's left hip is.
    const std::size_t hand = 7, hip_left = 12, hip_right = 16;
    const float* h = leader.frame(t + 1) + 3 * hand;
    const float* f = follower.frame(t);
    const float* seen = row + c + 3 * hand;
    EXPECT_NEAR(std::hypot(seen[0], seen[2]), std::hypot(h[0] - f[0], h[2] - f[2]), 1e-5);
    EXPECT_FLOAT_EQ(seen[1], h[1]);
    const double side = (h[0] - f[0]) * (f[3 * hip_left] - f[3 * hip_right]) +
                        (h[2] - f[2]) * (f[3 * hip_left + 2] - f[3 * hip_right + 2]);
    EXPECT_EQ(seen[0] > 0, side > 0);
  }
  // The other way round, B leads: A's frames come first.
  const std::vector<float> swapped = partner_rows(couple, codec, {.leader = 1}, "corpus");
  const std::vector<float> own_a = codec.encode_clip(leader);
  for (std::size_t d = 0; d < c; ++d) EXPECT_EQ(swapped[d], own_a[d]);
}

TEST(PartnerFrames, AZeroedLeaderIsSilent) {
  const Clip& couple = couple_corpus().clips[0].clip;
  const FrameCodec codec(Coordinates::RootRelative, kinect25_skeleton());
  const std::vector<float> rows = partner_rows(couple, codec, {.leader_zeroed = true}, "corpus");
  for (std::size_t t = 0; t + 1 < couple.frames(); ++t)
    for (std::size_t d = 75; d < 150; ++d) ASSERT_EQ(rows[t * 150 + d], 0.f);
}

// --follower-root leader: the follower's frame holds two values more, where
// it stands from its leader's root (or, the leader zeroed, from its first).
TEST(PartnerFrames, AFollowerPlacedFromItsLeaderHoldsItsOffsetFromIt) {
  const Clip& couple = couple_corpus().clips[0].clip;
  const FrameCodec codec(Coordinates::RootRelative, kinect25_skeleton());
  EXPECT_EQ(model::own_width(codec, true), 77);
  const std::vector<float> integrated = partner_rows(couple, codec, {}, "corpus");
  const Clip leader = dancer_of(couple, 0), follower = dancer_of(couple, 1);
  for (const bool zeroed : {false, true}) {
    const std::vector<float> placed =
        partner_rows(couple, codec, {.leader_zeroed = zeroed, .root_from_leader = true}, "corpus");
    ASSERT_EQ(placed.size(), (couple.frames() - 1) * 152);
    for (std::size_t t : {std::size_t{0}, std::size_t{57}, couple.frames() - 2}) {
      const float* row = placed.data() + t * 152;
      const float* anchor = leader.frame(zeroed ? 0 : t);  // the root is joint 0
      EXPECT_FLOAT_EQ(row[75], follower.frame(t)[0] - anchor[0]);
      EXPECT_FLOAT_EQ(row[76], follower.frame(t)[2] - anchor[2]);
      for (std::size_t d = 0; d < 75; ++d) ASSERT_EQ(row[d], integrated[t * 150 + d]) << d;
      for (std::size_t d = 75; d < 150; ++d) ASSERT_EQ(row[d + 2], zeroed ? 0.f : integrated[t * 150 + d]) << d;
    }
  }
  const ModelFrames frames =
      partner_frames(couple_corpus(), Coordinates::RootRelative, {.root_from_leader = true}, "corpus");
  EXPECT_EQ(frames.dims, 152);
  EXPECT_EQ(frames.condition, 75);
  // The pull: the root's velocity moves model::kLeaderPull of the way to where the offset puts it.
  float frame[75] = {};
  frame[0] = 0.01f, frame[2] = -0.02f;
  const float anchor[3] = {1, 0, 2}, offset[2] = {0.5f, -0.5f};
  model::pull_to_offset(0, {1.2, 0.9, 1.6}, anchor, offset, frame);
  EXPECT_NEAR(frame[0], (1 - model::kLeaderPull) * 0.01 + model::kLeaderPull * (1.5 - 1.2), 1e-6);
  EXPECT_NEAR(frame[2], (1 - model::kLeaderPull) * -0.02 + model::kLeaderPull * (1.5 - 1.6), 1e-6);
  EXPECT_EQ(frame[1], 0.f);
}

// --follower-velocity leader: the root's velocity slot holds the follower's
// step less its leader's; model::with_leader_step gives the follower's own back.
TEST(PartnerFrames, AFollowerMovingWithItsLeaderHoldsItsVelocityRelativeToIt) {
  const Clip& couple = couple_corpus().clips[0].clip;
  const FrameCodec codec(Coordinates::RootRelative, kinect25_skeleton());
  const std::vector<float> own = partner_rows(couple, codec, {}, "corpus");
  const std::vector<float> rows = partner_rows(couple, codec, {.velocity_from_leader = true}, "corpus");
  ASSERT_EQ(rows.size(), own.size());
  const Clip leader = dancer_of(couple, 0);
  for (std::size_t t : {std::size_t{0}, std::size_t{1}, std::size_t{57}, couple.frames() - 2}) {
    const float* row = rows.data() + t * 150;
    const float* mine = own.data() + t * 150;
    const std::size_t step = std::max<std::size_t>(t, 1);  // the first frame's velocity is the second's
    EXPECT_FLOAT_EQ(row[0], mine[0] - (leader.frame(step)[0] - leader.frame(step - 1)[0])) << t;
    EXPECT_FLOAT_EQ(row[2], mine[2] - (leader.frame(step)[2] - leader.frame(step - 1)[2])) << t;
    for (std::size_t d = 1; d < 150; ++d)
      if (d != 2) {
        ASSERT_EQ(row[d], mine[d]) << t << " " << d;
      }
    std::vector<float> back(row, row + 75);
    model::with_leader_step(0, leader, t, 1.f, back.data());
    EXPECT_NEAR(back[0], mine[0], 1e-6);
    EXPECT_NEAR(back[2], mine[2], 1e-6);
  }
  // Baseline 1 hears nothing: with the leader zeroed the velocity is the follower's own.
  const std::vector<float> zeroed =
      partner_rows(couple, codec, {.leader_zeroed = true, .velocity_from_leader = true}, "corpus");
  for (std::size_t t = 0; t + 1 < couple.frames(); ++t)
    for (std::size_t d = 0; d < 75; ++d) ASSERT_EQ(zeroed[t * 150 + d], own[t * 150 + d]) << t << " " << d;
  TrainConfig c;
  c.partner = model::PartnerRoles{.velocity_from_leader = true};
  c.coords = Coordinates::RootRelative;
  EXPECT_NO_THROW(c.validate());
  const nlohmann::json j = to_json(c);
  EXPECT_EQ(j.at("partner").at("follower_velocity"), "leader");
  EXPECT_FALSE(j.at("partner").contains("follower_root"));
  const TrainConfig read = train_config_from_json(j, "config.json");
  ASSERT_TRUE(read.partner);
  EXPECT_TRUE(read.partner->velocity_from_leader);
  EXPECT_FALSE(read.partner->root_from_leader);
  c.partner->root_from_leader = true;
  EXPECT_NO_THROW(c.validate());  // placed from the leader and moving with it
  c.partner->root_from_leader = false;
  c.partner->velocity_from_leader = false;
  EXPECT_FALSE(to_json(c).at("partner").contains("follower_velocity"));  // earlier partner runs' config.json read the same
  EXPECT_FALSE(train_config_from_json(to_json(c), "config.json").partner->velocity_from_leader);
  c.partner->velocity_from_leader = true;
  c.coords = Coordinates::World;
  EXPECT_THROW(c.validate(), ParameterError);
  // A solo run has no roles to set (chor train refuses the flags without --partner: CliDuet).
  c.partner.reset();
  EXPECT_FALSE(to_json(c).contains("partner"));
  EXPECT_FALSE(train_config_from_json(to_json(c), "config.json").partner);
}

// A partner straying beyond its reach is drawn back a hundredth of the excess
// a frame, towards the anchor; within reach it moves as sampled.
TEST(PartnerFrames, APartnerBeyondItsReachIsDrawnBackTowardsItsLeader) {
  const float anchor[3] = {1.f, 0.9f, 2.f};
  std::vector<float> frame(75, 0.f);
  frame[0] = 0.1f;    // X velocity: out to 3.1 m in front of its leader's right, 1 m beyond reach
  frame[2] = 0.f;
  frame[1] = 0.93f;   // the root's height is not the floor's
  EXPECT_TRUE(model::pull_within_reach(0, Vec3{4.f, 0.9f, 2.f}, anchor, 2.1, frame.data()));
  EXPECT_NEAR(frame[0], 0.1 - model::kReachPull * 1.0, 1e-6);
  EXPECT_FLOAT_EQ(frame[2], 0.f);
  EXPECT_FLOAT_EQ(frame[1], 0.93f);
  // Diagonal: pulled along the line to the anchor, on both floor axes alike.
  frame[0] = 0.f;
  EXPECT_TRUE(model::pull_within_reach(0, Vec3{4.f, 0.9f, 5.f}, anchor, 0.5, frame.data()));
  const double excess = std::hypot(3.0, 3.0) - 0.5;
  EXPECT_NEAR(frame[0], -model::kReachPull * excess / std::sqrt(2.0), 1e-6);
  EXPECT_NEAR(frame[2], -model::kReachPull * excess / std::sqrt(2.0), 1e-6);
  // Within reach (and at it) nothing changes.
  const std::vector<float> before = frame;
  EXPECT_FALSE(model::pull_within_reach(0, Vec3{1.5f, 0.9f, 2.f}, anchor, 10, frame.data()));
  EXPECT_EQ(frame, before);
}

// The reach is the 75th percentile of the training takes' root distance; the held-out take's is not read.
TEST(PartnerFrames, TheReachIsHowFarTheTrainingCouplesStandApart) {
  Corpus corpus = couple_corpus();
  std::vector<double> apart;
  for (const CorpusClip& cc : corpus.clips) {
    if (cc.split != Split::Train) continue;
    const Clip a = dancer_of(cc.clip, 0), b = dancer_of(cc.clip, 1);
    for (std::size_t t = 0; t < a.frames(); ++t)
      apart.push_back(std::hypot(a.frame(t)[0] - b.frame(t)[0], a.frame(t)[2] - b.frame(t)[2]));
  }
  std::sort(apart.begin(), apart.end());
  const double reach = couple_reach(corpus);
  EXPECT_DOUBLE_EQ(reach, apart[static_cast<std::size_t>(0.75 * static_cast<double>(apart.size() - 1))]);
  EXPECT_GT(reach, 0.3);  // 01+16's roots stay 0.3-1.9 m apart
  EXPECT_LT(reach, 1.9);
  // Moving the held-out couple apart changes nothing.
  for (CorpusClip& cc : corpus.clips) {
    if (cc.split != Split::Validation) continue;
    for (std::size_t t = 0; t < cc.clip.frames(); ++t)
      for (std::size_t j = 25; j < 50; ++j) cc.clip.positions[t * 150 + 3 * j] += 30.f;  // dancer B, 30 m along X
  }
  EXPECT_DOUBLE_EQ(couple_reach(corpus), reach);
}

TEST(PartnerFrames, ACorpusOfCouplesBecomesRowsWithItsSplitsAndTheirNormalization) {
  const ModelFrames frames = partner_frames(couple_corpus(), Coordinates::RootRelative, {}, "corpus");
  EXPECT_EQ(frames.dims, 150);
  EXPECT_EQ(frames.condition, 75);
  ASSERT_EQ(frames.entries.size(), 2u);
  std::size_t validation = 0;
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(frames.entries[i].split, couple_corpus().clips[i].split);
    EXPECT_EQ(frames.entries[i].frames.size(), (couple_corpus().clips[i].clip.frames() - 1) * 150);
    validation += frames.entries[i].split == Split::Validation;
  }
  EXPECT_EQ(validation, 1u);  // one whole take held out
  ASSERT_EQ(frames.normalization.mean.size(), 150u);
  // The leader's heights are in metres above the floor: their mean is the hips' height or so.
  EXPECT_GT(frames.normalization.mean[75 + 1], 0.5f);
  EXPECT_LT(frames.normalization.mean[75 + 1], 1.3f);
  const Sequences seqs = normalized_sequences(frames, Split::Train);
  EXPECT_EQ(seqs.predicted(), 75);
}

TEST(PartnerFrames, ASoloCorpusIsRefused) {
  Corpus solo = couple_corpus();
  solo.skeleton = kinect25_skeleton();
  test::expect_input_error([&] { partner_frames(solo, Coordinates::RootRelative, {}, "solo-corpus"); }, "solo-corpus",
                           "skeleton");
}

// --follower-root: a partner's root-relative setting, in config.json only when placed from the leader.
TEST(PartnerFrames, AFollowerPlacedFromItsLeaderIsAPartnersRootRelativeSetting) {
  TrainConfig c;
  c.partner = model::PartnerRoles{.root_from_leader = true};
  c.coords = Coordinates::RootRelative;
  EXPECT_NO_THROW(c.validate());
  nlohmann::json j = to_json(c);
  EXPECT_EQ(j.at("partner").at("follower_root"), "leader");
  EXPECT_TRUE(train_config_from_json(j, "config.json").partner->root_from_leader);
  j["partner"]["follower_root"] = "floating";
  test::expect_input_error([&] { train_config_from_json(j, "config.json"); }, "config.json", "train.partner.follower_root");
  c.partner->root_from_leader = false;
  j = to_json(c);
  EXPECT_FALSE(j.at("partner").contains("follower_root"));  // earlier partner runs' config.json read the same
  EXPECT_FALSE(train_config_from_json(j, "config.json").partner->root_from_leader);
  c.partner->root_from_leader = true;
  c.coords = Coordinates::World;
  EXPECT_THROW(c.validate(), ParameterError);
}

TEST(PartnerFrames, TheDancersOfACorpusAreItsClipsTwiceOnOneBody) {
  const Corpus dancers = dancers_corpus(couple_corpus());
  EXPECT_EQ(dancers.skeleton_name, "kinect25");
  EXPECT_TRUE(dancers.skeleton.same_joints(kinect25_skeleton()));
  ASSERT_EQ(dancers.clips.size(), 4u);
  EXPECT_EQ(dancers.clips[1].clip.name, couple_corpus().clips[0].clip.name + "/B");
  EXPECT_EQ(dancers.clips[3].split, couple_corpus().clips[1].split);
}

}  // namespace
}  // namespace chor::train
