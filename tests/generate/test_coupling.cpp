// A generation's coupling to a partner's leader (generate/coupling.hpp) and
// its settle steps (generate/frame_filters.hpp), on the shipped models.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include "generate/coupling.hpp"
#include "generate/frame_filters.hpp"
#include "generate/generate.hpp"
#include "generate/partner.hpp"
#include "motion/bones.hpp"
#include "motion/foot_plant.hpp"
#include "motion/pose.hpp"
#include "test_util.hpp"

namespace chor::generate {
namespace {

namespace fs = std::filesystem;

const model::Model& solo() {
  static const model::Model m = model::load_run(fs::path(CHOR_SOURCE_DIR) / "models" / "cmu-dance");
  return m;
}
const model::Model& duet() {
  static const model::Model m = model::load_run(fs::path(CHOR_SOURCE_DIR) / "models" / "salsa-duet");
  return m;
}
FrameCodec codec_of(const model::Model& m) { return FrameCodec(m.coords, m.skeleton, m.run.string()); }

Clip solo_prime() { return read_prime(solo(), test::shared_data("cmu-dance/indian/08.bvh"), {0, 120}, {}); }
Clip duet_leader() {
  ImportOptions sixty;  // CMU's salsa files say 120 fps; they hold 60
  sixty.fps_in = {parse_fps_override("60")};
  return read_prime(duet(), test::shared_data("cmu-dance/salsa/02.bvh"), {0, 120}, sixty);
}

TEST(Coupling, ASoloModelReadsNothingMoreAndIsNeverPulled) {
  const Clip prime = solo_prime();
  const FrameCodec codec = codec_of(solo());
  const auto alone = coupling_of(solo(), codec, prime, {}, nullptr);
  const int read = solo().network.layout.config.read_width();
  std::vector<float> row(static_cast<std::size_t>(read), 0.5f);
  const std::vector<float> before = row;
  alone->prime_row(3, prime.frame(3), row.data());
  EXPECT_FALSE(alone->pull(prime.frames(), 0, StreamState{}, row.data()));
  alone->reencoded(prime.frames(), prime.frame(0), row.data());
  EXPECT_FALSE(alone->read_leader(prime.frames() + 1, prime.frame(0), row.data()));
  EXPECT_EQ(row, before);
  EXPECT_EQ(alone->frames_left(1000), -1);
  EXPECT_EQ(partner_reach(solo(), {.reach = 2.0}), 0);
  EXPECT_THROW(coupling_of(solo(), codec, prime, {}, &prime), std::invalid_argument);
}

TEST(Coupling, APartnerReadsItsLeaderToItsLastFrameAndIsDrawnBackBeyondReach) {
  const Clip leader = duet_leader();
  ASSERT_EQ(leader.frames(), 60u);
  const Clip start = facing_start(leader, 20);
  const FrameCodec codec = codec_of(duet());
  EXPECT_THROW(coupling_of(duet(), codec, start, {}, nullptr), std::invalid_argument);
  EXPECT_THROW(coupling_of(duet(), codec, leader, {}, &leader), std::invalid_argument);  // not longer than the prime
  ASSERT_TRUE(duet().partner && duet().partner->velocity_from_leader && !duet().partner->root_from_leader);
  EXPECT_EQ(partner_reach(duet(), {}), duet().partner->reach_m);
  const auto near = coupling_of(duet(), codec, start, {.reach = 0.2}, &leader);
  EXPECT_EQ(near->frames_left(0), 40);
  EXPECT_EQ(near->frames_left(40), 0);
  const int own = duet().network.layout.config.input, read = duet().network.layout.config.read_width();
  ASSERT_GT(read, own);
  std::vector<float> frame(static_cast<std::size_t>(read), 0.f);
  ASSERT_TRUE(near->read_leader(59, start.frame(0), frame.data()));
  EXPECT_TRUE(std::any_of(frame.begin() + own, frame.end(), [](float v) { return v != 0; }));  // the leader, seen
  EXPECT_FALSE(near->read_leader(60, start.frame(0), frame.data()));  // none after its last frame
  // A follower 30 m from its leader is drawn back within a reach; with none it strays as sampled.
  StreamState far{Vec3{30, 0, 30}, 0};
  std::vector<float> drawn(static_cast<std::size_t>(read), 0.f), left = drawn;
  EXPECT_TRUE(near->pull(30, 0, far, drawn.data()));
  EXPECT_FALSE(coupling_of(duet(), codec, start, {.reach = 0}, &leader)->pull(30, 0, far, left.data()));
  EXPECT_NE(drawn, left);
}

// The filters run in the order hold bones, rigid, plant feet, each from the
// frame before (the prime's last at first), as the generator runs them.
// The closest of the two dancers' hand joints, each frame.
std::vector<double> hands_apart(const Clip& a, const Clip& b) {
  std::vector<int> hands;
  for (const char* name : {"WristLeft", "HandLeft", "HandTipLeft", "ThumbLeft", "WristRight", "HandRight",
                           "HandTipRight", "ThumbRight"})
    hands.push_back(static_cast<int>(*a.skeleton.find(name)));
  std::vector<double> out;
  for (std::size_t t = 0; t < std::min(a.frames(), b.frames()); ++t) {
    double best = INFINITY;
    for (int i : hands)
      for (int j : hands) {
        const float *p = a.frame(t) + 3 * i, *q = b.frame(t) + 3 * j;
        best = std::min(best, std::hypot(double(p[0] - q[0]), double(p[1] - q[1]), double(p[2] - q[2])));
      }
    out.push_back(best);
  }
  return out;
}

double median_of(std::vector<double> v) {  // the upper median
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

// The shipped partner's hands stay apart as it samples them; held, they meet (issue 30).
// chor live's partner: a leader given a frame at a time (Generator::extend_leader) is let go of behind the
// partner, so that hours of it hold a bounded number of frames; the partner dances exactly as it does for the
// whole leader given at once.
TEST(Coupling, AStreamedLeaderIsLetGoOfBehindThePartnerWhoDancesAsForTheWholeOne) {
  ImportOptions sixty;
  sixty.fps_in = {parse_fps_override("60")};
  Clip leader = read_prime(duet(), test::shared_data("cmu-dance/salsa/02.bvh"), {0, 2100}, sixty);
  leader.positions.insert(leader.positions.end(), leader.positions.begin(), leader.positions.end());  // twice over
  ASSERT_EQ(leader.frames(), 2100u);  // 70 s at 30 fps: 3.5 times kLeaderKept
  const Clip start = facing_start(slice_frames(leader, 0, 30), 30);
  Settings settings;
  settings.variations = 2;
  Generator whole(duet(), start, settings, &leader);
  const Clip first = slice_frames(leader, 0, 31);
  Generator streamed(duet(), start, settings, &first);
  std::size_t most_held = 0;
  long frames = 0;
  for (std::size_t t = 31; t <= leader.frames(); ++t) {
    while (streamed.frames_left() > 0) {
      const std::vector<float> a = streamed.next(), b = whole.next();
      ASSERT_EQ(a, b) << "frame " << frames;
      ++frames;
    }
    if (t < leader.frames()) streamed.extend_leader(leader.frame(t));
    most_held = std::max(most_held, streamed.leader_frames_held());
  }
  EXPECT_EQ(frames, 2100 - 30);
  EXPECT_EQ(whole.frames_left(), 0);
  EXPECT_LE(most_held, 2 * kLeaderKept + 1);
  EXPECT_GE(most_held, kLeaderKept);
}

TEST(Coupling, APartnerHoldsItsLeadersHands) {
  ImportOptions sixty;
  sixty.fps_in = {parse_fps_override("60")};
  const Clip leader = read_prime(duet(), test::shared_data("cmu-dance/salsa/05.bvh"), {0, 1200}, sixty);
  Settings free{.variations = 2, .sampling = verb_sampling(), .rigid = true, .plant_feet = true};
  Settings holding = free;
  holding.hold_hands = true;
  const Clip start = facing_start(leader, 30);
  const std::vector<Clip> apart = partners(duet(), leader, start, free), held = partners(duet(), leader, start, holding);
  for (int k = 0; k < 2; ++k) {
    const std::vector<double> a = hands_apart(leader, apart[k]), h = hands_apart(leader, held[k]);
    const auto meet = [](const std::vector<double>& d) {
      return static_cast<double>(std::count_if(d.begin(), d.end(), [](double x) { return x < 0.10; })) / d.size();
    };
    EXPECT_GT(median_of(a), 0.35) << k;  // as sampled: apart (real partners: 0.16 m), meeting in 2 % of frames
    EXPECT_GT(meet(h), meet(a) + 0.15) << k;  // held: in 21-41 % (real partners: 38 %)
  }
}

TEST(FrameFilters, TheSettleStepsRunInOrderFromThePrimesLastFrame) {
  const Clip prime = solo_prime();
  model::Model m = solo();
  m.coords = Coordinates::RootRelative;  // a grounded model's run inside one more (below)
  const auto filters = settle_filters(m, prime, {.hold_bones = true, .rigid = true, .plant_feet = true}, 2);
  ASSERT_EQ(filters.size(), 3u);
  const std::size_t values = prime.joints() * 3;
  const float* last = prime.frame(prime.frames() - 1);
  std::vector<float> frame(prime.frame(prime.frames() - 3), prime.frame(prime.frames() - 3) + values);
  for (std::size_t i = 0; i < values; ++i) frame[i] *= 1.05f;  // stretched off the body and the floor
  std::vector<float> expected = frame;
  BoneHolder(m.skeleton, median_bone_lengths(prime)).hold(expected.data(), last);
  PoseSolver rigid(m.skeleton, rest_offsets_at_clip_lengths(prime),
                   m.stiff_joints.empty() ? stiff_joints(prime) : m.stiff_joints);
  rigid.solve(expected.data());
  rigid.solved_frame(expected.data());
  FootPlant(prime).plant(last, expected.data());
  for (const auto& filter : filters) filter->apply(1, frame.data());
  EXPECT_EQ(frame, expected);
  EXPECT_NE(frame, std::vector<float>(prime.frame(prime.frames() - 3), prime.frame(prime.frames() - 3) + values));
  EXPECT_TRUE(settle_filters(m, prime, {}, 2).empty());
  EXPECT_EQ(settle_filters(m, prime, {.plant_feet = true}, 2).size(), 1u);
  model::Model rotations = m;  // decoded on the prime's body already
  rotations.coords = Coordinates::Rotations;
  EXPECT_TRUE(settle_filters(rotations, prime, {.hold_bones = true, .rigid = true, .plant_feet = true}, 2).empty());
}

// A grounded model's frame runs through the same filters, then moves up or
// down as a whole until its lowest foot is back at the height it was sampled at.
TEST(FrameFilters, AGroundedFrameKeepsItsSampledLowestFoot) {
  const Clip prime = solo_prime();
  model::Model m = solo();
  m.coords = Coordinates::RootRelative;
  const std::size_t values = prime.joints() * 3;
  std::vector<float> sampled(prime.frame(prime.frames() - 3), prime.frame(prime.frames() - 3) + values);
  for (std::size_t i = 0; i < values; ++i) sampled[i] *= 1.05f;
  const std::vector<int> feet = foot_joints_or_all(m.skeleton);
  auto lowest = [&](const std::vector<float>& f) {
    float low = f[3 * feet[0] + 1];
    for (int j : feet) low = std::min(low, f[3 * j + 1]);
    return low;
  };
  std::vector<float> root_relative = sampled, grounded = sampled;
  for (const auto& filter : settle_filters(m, prime, {.rigid = true, .plant_feet = true}, 1))
    filter->apply(0, root_relative.data());
  m.coords = Coordinates::Grounded;
  const auto filters = settle_filters(m, prime, {.rigid = true, .plant_feet = true}, 1);
  ASSERT_EQ(filters.size(), 1u) << "the filters inside one that keeps the ground";
  filters[0]->apply(0, grounded.data());
  EXPECT_GT(std::abs(lowest(root_relative) - lowest(sampled)), 1e-3f) << "the filters move the feet";
  EXPECT_NEAR(lowest(grounded), lowest(sampled), 1e-6);
  for (std::size_t j = 0; j < prime.joints(); ++j) {
    EXPECT_NEAR(grounded[3 * j], root_relative[3 * j], 1e-6) << "the same filtered frame, joint " << j;
    EXPECT_NEAR(grounded[3 * j + 1] - root_relative[3 * j + 1], lowest(sampled) - lowest(root_relative), 1e-5);
    EXPECT_NEAR(grounded[3 * j + 2], root_relative[3 * j + 2], 1e-6);
  }
}

}  // namespace
}  // namespace chor::generate
