// A partner model's frames (issue 16): what the follower of a couple reads at
// each frame. Its own frame in the run's coordinates, which the MDN predicts,
// then its leader's next frame as the follower sees it, which the network
// reads and never predicts (nn::ModelConfig::condition). Row t holds
// [follower frame t | leader frame t+1 relative to the follower's root at t],
// so the row that predicts the follower's frame t+1 has read the leader's
// frame t+1: the partner answers the leader's current frame, one frame of
// latency live, and a couple clip of n frames gives n - 1 rows.
#pragma once
#include <cstddef>
#include <string>

#include "motion/corpus.hpp"
#include "motion/coordinates.hpp"
#include "train/windows.hpp"

namespace chor::train {

// Where the follower looks from: its root, and its hips, whose line gives the
// way it faces (a body whose left is +X faces +Z).
struct Viewpoint {
  std::size_t joints = 0;
  int root = 0, hip_left = -1, hip_right = -1;
};
// The viewpoint of a body: InputError naming `where` unless it has HipLeft and HipRight.
Viewpoint viewpoint_of(const Skeleton& body, const std::string& where);

// What the follower reads of its leader: `leader`'s joints [joints * 3]
// relative to the follower's root on the floor, in the follower's own axes
// (X to its left, Z ahead, from its hips in `follower`, its frame's
// positions); heights stay as they are. So a leader one metre ahead reads
// the same whichever way the couple faces in the room.
void leader_as_seen(const Viewpoint& view, const float* leader, const float* follower, float* out);

// Who leads and whether the follower may see it.
struct PartnerRoles {
  int leader = 0;             // dancer 0 (A) leads, dancer 1 (B) follows; 1: the other way round
  bool leader_zeroed = false;  // baseline 1: the leader's values are all zero, so the model dances alone
  bool root_from_leader = false;  // the follower's frame also holds its floor offset from anchor_of (TrainConfig)
  bool velocity_from_leader = false;  // its root's velocity is relative to the leader's (with_leader_step)
};

// A follower whose velocity is its leader's (PartnerRoles::velocity_from_leader,
// --follower-velocity leader): its root's floor velocity slot holds how much
// faster than its leader's root it moves, so moving with the leader is the
// network's easy answer. Adds `sign` (1: back to its own; -1: relative) times
// the leader's root step into frame t (the first frame's is the second's, as
// the codec's) to a root-relative model frame's velocity. With the leader
// zeroed (baseline 1) the velocity stays its own: it hears nothing.
void with_leader_step(int root_index, const Clip& leader, std::size_t t, float sign, float* model_frame);

// A follower placed from its leader (PartnerRoles::root_from_leader) has two
// values more than its codec's frame: where its root stands over the floor
// (X, Z) from anchor_of. Generation integrates the root's velocity, as a solo
// dancer's, and each frame pulls the root this share of the way to where
// those two values put it: the velocity keeps the steps smooth, the offset
// keeps the follower from drifting away (an integrated root alone wandered
// to 5-7 m from its leader; the offset alone jittered at 7x real jerk).
constexpr int kOffsetValues = 2;
constexpr double kLeaderPull = 0.05;
int own_width(const FrameCodec& codec, bool root_from_leader);

// What a follower placed from its leader (PartnerRoles::root_from_leader)
// stands relative to in frame t: the leader's root [3 values], or with the
// leader zeroed its first frame's, so that baseline 1 hears nothing after it.
const float* anchor_of(const Clip& leader, std::size_t t, bool leader_zeroed);

// The two values: `root`'s floor offset from `anchor` (3 values each).
void floor_offset(const float* root, const float* anchor, float* offset);
// A root-relative frame's root velocity (X, Z: its slot's) pulled by
// kLeaderPull from where it takes the root from `previous_root` to where
// `offset` from `anchor` places it.
void pull_to_offset(int root_index, const Vec3& previous_root, const float* anchor, const float* offset,
                    float* model_frame);

// How far a partner may stray from its leader before generation draws it
// back: the kReachQuantile of the distance between the roots over the floor in
// a couple corpus's training takes, metres (config.json's partner_reach_m).
// Nothing in a partner's own frames holds the distance, and unheld the
// followers wandered off (median 2.3-3.2 m from their leaders; real 0.74).
constexpr double kReachQuantile = 0.75;
double couple_reach(const Corpus& couples);
// Where a root-relative frame's root velocity (X, Z) would take the root from
// `previous_root` beyond `reach` from `anchor` (anchor_of) over the floor,
// pulls it back by kReachPull of the excess; true when it did. Within reach
// the partner moves as sampled, so its travel with its leader stays its own.
constexpr double kReachPull = 0.01;
bool pull_within_reach(int root_index, const Vec3& previous_root, const float* anchor, double reach,
                       float* model_frame);

// One couple clip's rows [frames - 1, codec.width() + 3 * joints] in raw
// units (not normalized): the follower encoded by `codec` (a codec of the
// couple's body, motion/couple_clip.hpp's body_of_couple; then its floor
// offset with roles.root_from_leader), then leader_as_seen. InputError naming `where` for a clip of under 2 frames.
std::vector<float> partner_rows(const Clip& couple, const FrameCodec& codec, PartnerRoles roles,
                                const std::string& where);

// The one dancer's body a corpus of couples holds; InputError naming
// `corpus_path` for a corpus of one dancer.
Skeleton partner_body(const Corpus& couples, const std::string& corpus_path);

// A couple corpus (every clip two dancers) as a partner model's frames, the
// follower in `coords` on the couple's body: dims = the codec's width + 3 *
// joints (+ kOffsetValues placed from its leader), condition = 3 * joints,
// normalized by the training rows.
// InputError naming `corpus_path` unless it is a couple corpus.
ModelFrames partner_frames(const Corpus& couples, Coordinates coords, PartnerRoles roles,
                           const std::string& corpus_path);

// The dancers of a couple corpus as a corpus of one-body clips, each couple's
// two in its split, on the body's skeleton (its name without "-couple"): what
// a partner run's skeleton and stiff joints come from.
Corpus dancers_corpus(const Corpus& couples);

}  // namespace chor::train
