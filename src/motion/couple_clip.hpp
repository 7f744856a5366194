// Two dancers in one clip: a couple recorded together, in one world frame and
// at one rate, as one clip of 2 x N joints (dancer A's joints, then dancer
// B's, each named "A:"/"B:" before the body's joint name). The skeleton is two
// trees, one a dancer, so everything that works per joint (resampling,
// storage, mirroring and turning both bodies about one axis, rendering) keeps
// the couple together, and a corpus that splits by whole clips holds out whole
// takes, never one partner of a take.
#pragma once
#include <array>
#include <string>
#include <string_view>

#include "motion/clip.hpp"

namespace chor {

inline constexpr std::array<std::string_view, 2> kDancerPrefixes = {"A:", "B:"};

// The couple's skeleton: `body` twice, B's parents offset by body.size(),
// rest offsets (if any) twice.
Skeleton couple_skeleton(const Skeleton& body);
// True for a skeleton couple_skeleton made: two roots, A's joints then B's,
// the same body under both prefixes.
bool is_couple(const Skeleton& skeleton);
// The one body a couple's skeleton holds twice (prefixes dropped).
// std::logic_error unless is_couple.
Skeleton body_of_couple(const Skeleton& couple);

// Dancer `which` (0: A, 1: B) of a couple clip, as a clip of its own on the
// body's skeleton ("NAME/A"), its confidence with it; its source path is
// that dancer's file where the couple's source names B's (partner_path).
Clip dancer_of(const Clip& couple, int which);
// A and B in one clip. Both must be on the same skeleton and at the same rate
// and have the same number of frames (couple_of in couple_import.hpp aligns
// recordings first). std::logic_error otherwise.
Clip join_dancers(const Clip& a, const Clip& b, const std::string& name);
// The same couple with A and B swapped: the other partner leads (the
// source's path and partner_path swapped too).
Clip swap_dancers(const Clip& couple);

}  // namespace chor
