#include "generate/partner.hpp"

#include <array>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

#include "common/errors.hpp"
#include "model/partner_encoding.hpp"
#include "motion/couple_clip.hpp"

namespace chor::generate {

namespace {

// The leader's forward on the floor in frame t: its left (hip to hip)
// turned a quarter to the right, for a body whose left is +X when it faces +Z.
std::array<double, 2> forward_of(const Clip& leader, std::size_t t = 0) {
  const model::Viewpoint view =
      model::viewpoint_of(leader.skeleton, leader.source.path.empty() ? leader.name : leader.source.path);
  const float* l = leader.frame(t) + 3 * view.hip_left;
  const float* r = leader.frame(t) + 3 * view.hip_right;
  const double x = l[0] - r[0], z = l[2] - r[2], n = std::hypot(x, z);
  if (!(n > 1e-6)) return {0, 1};
  return {-z / n, x / n};
}

// Where a dancer stands on the floor in frame t: its root's (x, z) and its forward.
struct Stance {
  double x, z;
  std::array<double, 2> forward;
};

Stance stance_of(const Clip& leader, std::size_t t) {
  const float* root = leader.frame(t) + 3 * root_joint(leader.skeleton);
  return {root[0], root[2], forward_of(leader, t)};
}

}  // namespace

Clip read_couple_prime(const model::Model& model, const CouplePaths& files, const FrameRange& range,
                       const ImportOptions& options) {
  if (!is_couple(model.skeleton))
    throw ParameterError(fmt::format("--prime-partner: {} is a model of one dancer ({} joints); a prime of two is for "
                                     "a model trained on a couple corpus without --partner",
                                     model.run.string(), model.skeleton.size()));
  ImportOptions own_rate = options;
  own_rate.fps = 0;  // `range` is in the files' own frames, as a prime's
  const Clip couple = import_couple(files, own_rate, files.a.stem().string() + "+" + files.b.stem().string());
  const std::size_t end = range.end.value_or(couple.frames());
  if (range.begin >= end || end > couple.frames())
    throw ParameterError(fmt::format("{} and {}: frames {}-{} are not within the couple's {} frames (0-{})",
                                     files.a.string(), files.b.string(), range.begin, end, couple.frames(),
                                     couple.frames()));
  return conform_prime(model, slice_frames(couple, range.begin, end), options);
}

Clip continuing_start(const Clip& previous_leader, const Clip& partner, const Clip& leader, std::size_t frames) {
  if (frames == 0 || frames > partner.frames())
    throw std::logic_error(fmt::format("continuing_start: {} of the partner's {} frames", frames, partner.frames()));
  Clip start = slice_frames(partner, partner.frames() - frames, partner.frames());
  start.name = leader.name + "-partner";
  const Stance from = stance_of(previous_leader, previous_leader.frames() - 1), to = stance_of(leader, 0);
  // The turn that takes one forward onto the other, about the vertical: (x, z) -> (c x - s z, s x + c z).
  const double c = from.forward[0] * to.forward[0] + from.forward[1] * to.forward[1];
  const double s = from.forward[0] * to.forward[1] - from.forward[1] * to.forward[0];
  for (std::size_t i = 0; i < start.positions.size(); i += 3) {
    const double x = start.positions[i] - from.x, z = start.positions[i + 2] - from.z;
    start.positions[i] = static_cast<float>(to.x + c * x - s * z);
    start.positions[i + 2] = static_cast<float>(to.z + s * x + c * z);
  }
  return start;
}

Clip facing_start(const Clip& leader, std::size_t frames, double distance) {
  Clip start = slice_frames(leader, 0, std::min(frames, leader.frames()));
  start.name = leader.name + "-partner";
  const int root = root_joint(leader.skeleton);
  const auto forward = forward_of(leader);  // InputError for a leader without hips
  const double cx = leader.frame(0)[3 * root] + forward[0] * distance / 2;
  const double cz = leader.frame(0)[3 * root + 2] + forward[1] * distance / 2;
  // Half a turn about the vertical through (cx, cz): x -> 2 cx - x, z -> 2 cz - z.
  for (std::size_t i = 0; i < start.positions.size(); i += 3) {
    start.positions[i] = static_cast<float>(2 * cx - start.positions[i]);
    start.positions[i + 2] = static_cast<float>(2 * cz - start.positions[i + 2]);
  }
  return start;
}

std::vector<Clip> partners(const model::Model& model, const Clip& leader, const Clip& start, const Settings& settings,
                           const Progress& progress) {
  if (!model.partner)
    throw ParameterError(fmt::format("{} is a solo model: it continues a phrase (--prime), it does not dance with a "
                                     "leader (train one with chor train --partner on a corpus of couples)",
                                     model.run.string()));
  if (start.frames() >= leader.frames())
    throw ParameterError(fmt::format("the leader's {} frames leave nothing to dance after the partner's start of {}",
                                     leader.frames(), start.frames()));
  Settings checked = settings;
  checked.frames = static_cast<long>(leader.frames() - start.frames());
  checked.validate();
  // The Generator stands both on the floor by the start's floor and lifts the partners back to it.
  Generator generator(model, start, settings, &leader);
  std::vector<Clip> clips =
      generated_clips(model, leader.name + "-partner", settings.variations, &start, leader.frames());
  generate_into(generator, checked.frames, clips, progress);
  return clips;
}

}  // namespace chor::generate
