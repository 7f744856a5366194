// The real salsa partners as the couple tests read them: each dancer on
// Kinect25 at 30 fps (the takes are 60 fps whatever their headers say), and
// takes joined into a couple corpus that holds out whole takes.
#pragma once
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "motion/corpus.hpp"
#include "motion/couple_clip.hpp"
#include "motion/import.hpp"
#include "test_util.hpp"

namespace chor::test {

// Frames [begin, end) of salsa take file NN (end past the take: to its end).
inline Clip salsa_dancer(const std::string& number, std::size_t begin = 0, std::size_t end = SIZE_MAX) {
  ImportOptions o;
  o.fps_in = {parse_fps_override("60")};
  const Clip whole = import_clip(shared_data("cmu-dance/salsa/" + number + ".bvh"), o);
  return slice_frames(whole, begin, std::min(end, whole.frames()));
}

// The first `frames` frames of the takes (A's file, B's file) as couples "salsa/A+B".
inline Corpus salsa_couples(const std::vector<std::pair<std::string, std::string>>& takes, std::size_t frames,
                            double val_fraction) {
  std::vector<Clip> clips;
  for (const auto& [a, b] : takes)
    clips.push_back(join_dancers(salsa_dancer(a, 0, frames), salsa_dancer(b, 0, frames), fmt::format("salsa/{}+{}", a, b)));
  return build_corpus(std::move(clips), {.val_fraction = val_fraction, .mode = "clips", .seed = 1}, "kinect25-couple");
}

}  // namespace chor::test
