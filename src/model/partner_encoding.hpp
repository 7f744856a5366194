// What a partner model's frames hold beyond a solo dancer's, both ways: the
// encoding training writes into a partner's rows (train/partner_frames.hpp)
// and generation reads back from its samples (generate/generate.hpp). A
// partner model (issue 16) dances the follower of a couple beside a leader it
// reads and never predicts (nn::ModelConfig::condition): row t holds
// [follower frame t | leader frame t+1 relative to the follower's root at t].
#pragma once
#include <cstddef>
#include <optional>
#include <string>
#include <utility>

#include "motion/clip.hpp"
#include "motion/coordinates.hpp"
#include "motion/skeleton.hpp"

namespace chor::model {

// Where the follower looks from: its root, and its hips, whose line gives the
// way it faces (a body whose left is +X faces +Z).
struct Viewpoint {
  std::size_t joints = 0;
  int root = 0, hip_left = -1, hip_right = -1;
};
// A body's hips (left, right) by one of the usual names: HipLeft and HipRight
// (Kinect25), lThigh and rThigh (CMU), LeftUpLeg and RightUpLeg (Mixamo);
// none without them. Their line gives the way the body faces (eval's classifier reads its turning so).
std::optional<std::pair<int, int>> hip_joints(const Skeleton& body);
// The viewpoint of a body: InputError naming `where` unless it has hips (hip_joints).
Viewpoint viewpoint_of(const Skeleton& body, const std::string& where);

// What the follower reads of its leader: `leader`'s joints [joints * 3]
// relative to the follower's root on the floor, in the follower's own axes
// (X to its left, Z ahead, from its hips in `follower`, its frame's
// positions); heights stay as they are. So a leader one metre ahead reads
// the same whichever way the couple faces in the room.
void leader_as_seen(const Viewpoint& view, const float* leader, const float* follower, float* out);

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

// Where a root-relative frame's root velocity (X, Z) would take the root from
// `previous_root` beyond `reach` from `anchor` (anchor_of) over the floor,
// pulls it back by kReachPull of the excess; true when it did. Within reach
// the partner moves as sampled, so its travel with its leader stays its own.
// The reach is a couple corpus's (train::couple_reach, config.json's partner_reach_m).
constexpr double kReachPull = 0.01;
bool pull_within_reach(int root_index, const Vec3& previous_root, const float* anchor, double reach,
                       float* model_frame);

}  // namespace chor::model
