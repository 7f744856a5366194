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
#include "model/partner_encoding.hpp"
#include "model/run_config.hpp"
#include "train/windows.hpp"

namespace chor::train {

using model::PartnerRoles;  // model/run_config.hpp

// How far a partner may stray from its leader before generation draws it
// back: the kReachQuantile of the distance between the roots over the floor in
// a couple corpus's training takes, metres (config.json's partner_reach_m).
// Nothing in a partner's own frames holds the distance, and unheld the
// followers wandered off (median 2.3-3.2 m from their leaders; real 0.74).
constexpr double kReachQuantile = 0.75;
double couple_reach(const Corpus& couples);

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
