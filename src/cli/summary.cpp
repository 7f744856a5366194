#include "cli/summary.hpp"

#include <fmt/format.h>

#include "motion/couple_clip.hpp"

namespace chor::cli {

namespace {

void print_row(const char* label, std::size_t clips, std::size_t frames, double fps) {
  fmt::print("  {:<12} {:>6} {:>9} {:>9.2f}\n", label, clips, frames, static_cast<double>(frames) / fps / 60.0);
}

}  // namespace

void print_corpus_summary(const Corpus& c) {
  fmt::print("  skeleton     {}, {} joints ({} values a frame)\n", c.skeleton_name, c.skeleton.size(),
             c.skeleton.size() * 3);
  if (is_couple(c.skeleton))
    fmt::print("  dancers      2 (a couple corpus: {} joints each, A: then B:; validation holds out whole takes)\n",
               c.skeleton.size() / 2);
  fmt::print("  rate         {:g} fps\n", c.fps);
  fmt::print("  split        {} ({:g}% of frames for validation, seed {})\n\n", c.split_mode, c.val_fraction * 100,
             c.seed);
  fmt::print("  {:<12} {:>6} {:>9} {:>9}\n", "split", "clips", "frames", "minutes");
  print_row("train", c.clip_count(Split::Train), c.frames(Split::Train), c.fps);
  print_row("validation", c.clip_count(Split::Validation), c.frames(Split::Validation), c.fps);
  print_row("total", c.clips.size(), c.frames(Split::Train) + c.frames(Split::Validation), c.fps);
}

void print_skeleton(const Skeleton& s) {
  fmt::print("skeleton     {} joints\n", s.size());
  for (std::size_t j = 0; j < s.size(); ++j) {
    const int p = s.parents[j];
    std::string offset;
    if (!s.rest_offsets.empty())
      offset = fmt::format("  offset ({:+.3f}, {:+.3f}, {:+.3f}) m", s.rest_offsets[j][0], s.rest_offsets[j][1],
                           s.rest_offsets[j][2]);
    fmt::print("  {:>3} {:<16} parent {:<16}{}\n", j, s.names[j], p < 0 ? "-" : s.names[p], offset);
  }
}

void print_bounding_box(const BoundingBox& b) {
  fmt::print("bounding box x [{:.3f}, {:.3f}]  y [{:.3f}, {:.3f}]  z [{:.3f}, {:.3f}] m\n", b.min[0], b.max[0],
             b.min[1], b.max[1], b.min[2], b.max[2]);
}

}  // namespace chor::cli
