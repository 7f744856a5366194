// Dancing with a leader (issue 16): a partner model's generation. The leader
// is a recording, observed and never generated; each variation is a
// follower for the leader's whole length, in the leader's world frame.
#pragma once
#include <cstddef>
#include <vector>

#include "generate/generate.hpp"
#include "motion/couple_import.hpp"

namespace chor::generate {

// How far apart a partner starts when only the leader is given: about the
// salsa couples' median distance between their roots (eval/couple.hpp).
constexpr double kPartnerStartDistance = 1.0;
// And how long its start is: the network reads this much before it dances.
constexpr double kPartnerStartSeconds = 1.0;

// A start for a partner when only its leader is given: the leader's first
// `frames` frames turned half round about the vertical line `distance` / 2
// in front of the leader's first root (forward from its hips), so the
// partner faces the leader `distance` away and moves as it does.
// InputError naming the leader for a skeleton without hips
// (model::viewpoint_of, model::hip_joints).
Clip facing_start(const Clip& leader, std::size_t frames, double distance = kPartnerStartDistance);

// A start for a partner that has danced before, with another leader: the
// last `frames` frames of `partner` placed as they stood relative to
// `previous_leader`'s last frame, re-expressed relative to `leader`'s first
// (the same offset on the floor from its root, turned with its facing; heights
// kept), since the next leader may be recorded elsewhere in the room, facing
// elsewhere. A leader whose hips meet on the floor faces +Z, as facing_start
// takes it. std::logic_error unless 0 < frames <= partner's frames.
Clip continuing_start(const Clip& previous_leader, const Clip& partner, const Clip& leader, std::size_t frames);

// K partners for `leader` (on the model's skeleton and rate): each starts
// with `start` (the follower's first frames, at the leader's first frames'
// times) and is danced on to the leader's last frame, so each is as long as
// the leader. settings.frames and include_prime are not read.
// ParameterError for a solo model, or a start not shorter than the leader.
std::vector<Clip> partners(const model::Model& model, const Clip& leader, const Clip& start, const Settings& settings,
                           const Progress& progress = {});

// A model of both bodies (a solo model trained on a couple corpus: its
// skeleton is a couple's) continues a couple: the prime is two recordings,
// dancer A's and B's, imported and aligned as chor import --couples does
// (InputError naming both files when they cannot be, or are at two rates),
// `range` in their own frames, then on the model's rate. ParameterError for
// a model of one body.
Clip read_couple_prime(const model::Model& model, const CouplePaths& files, const FrameRange& range,
                       const ImportOptions& options);

}  // namespace chor::generate
