#include "motion/couple_clip.hpp"

#include <algorithm>
#include <stdexcept>
#include <utility>

namespace chor {

Skeleton couple_skeleton(const Skeleton& body) {
  Skeleton s;
  const int n = static_cast<int>(body.size());
  for (std::size_t d = 0; d < kDancerPrefixes.size(); ++d)
    for (int j = 0; j < n; ++j) {
      s.names.push_back(std::string(kDancerPrefixes[d]) + body.names[j]);
      s.parents.push_back(body.parents[j] < 0 ? -1 : body.parents[j] + static_cast<int>(d) * n);
      if (!body.rest_offsets.empty()) s.rest_offsets.push_back(body.rest_offsets[j]);
    }
  return s;
}

bool is_couple(const Skeleton& skeleton) {
  const std::size_t n = skeleton.size() / 2;
  if (n == 0 || skeleton.size() != 2 * n || skeleton.parents.size() != skeleton.size()) return false;
  for (std::size_t j = 0; j < n; ++j) {
    const std::string& a = skeleton.names[j];
    const std::string& b = skeleton.names[j + n];
    if (!a.starts_with(kDancerPrefixes[0]) || !b.starts_with(kDancerPrefixes[1])) return false;
    if (std::string_view(a).substr(2) != std::string_view(b).substr(2)) return false;
    const int pa = skeleton.parents[j], pb = skeleton.parents[j + n];
    if (pa >= static_cast<int>(n) || (pa < 0 ? pb != -1 : pb != pa + static_cast<int>(n))) return false;
  }
  return true;
}

Skeleton body_of_couple(const Skeleton& couple) {
  if (!is_couple(couple)) throw std::logic_error("body_of_couple: not a couple's skeleton");
  const std::size_t n = couple.size() / 2;
  Skeleton body;
  for (std::size_t j = 0; j < n; ++j) {
    body.names.push_back(couple.names[j].substr(2));
    body.parents.push_back(couple.parents[j]);
    if (!couple.rest_offsets.empty()) body.rest_offsets.push_back(couple.rest_offsets[j]);
  }
  return body;
}

Clip dancer_of(const Clip& couple, int which) {
  if (which != 0 && which != 1) throw std::logic_error("dancer_of: a couple has dancers 0 and 1");
  Clip out;
  out.skeleton = body_of_couple(couple.skeleton);
  out.name = couple.name + "/" + std::string(kDancerPrefixes[which].substr(0, 1));
  out.fps = couple.fps;
  out.source = couple.source;
  if (which == 1 && !couple.source.partner_path.empty()) out.source.path = couple.source.partner_path;
  out.source.partner_path.clear();
  const std::size_t n = out.skeleton.size(), frames = couple.frames(), first = which * n;
  out.positions.resize(frames * n * 3);
  for (std::size_t t = 0; t < frames; ++t)
    std::copy_n(couple.frame(t) + first * 3, n * 3, out.frame(t));
  if (!couple.confidence.empty()) {
    out.confidence.resize(frames * n);
    for (std::size_t t = 0; t < frames; ++t)
      std::copy_n(couple.confidence.data() + (t * 2 * n + first), n, out.confidence.data() + t * n);
  }
  return out;
}

Clip join_dancers(const Clip& a, const Clip& b, const std::string& name) {
  if (!a.skeleton.same_joints(b.skeleton)) throw std::logic_error("join_dancers: the dancers' skeletons differ");
  if (a.fps != b.fps || a.frames() != b.frames())
    throw std::logic_error("join_dancers: the dancers differ in rate or frame count");
  Clip out;
  out.name = name;
  out.skeleton = couple_skeleton(a.skeleton);
  out.fps = a.fps;
  out.source = a.source;
  const std::size_t n = a.joints(), frames = a.frames();
  out.positions.resize(frames * 2 * n * 3);
  for (std::size_t t = 0; t < frames; ++t) {
    std::copy_n(a.frame(t), n * 3, out.frame(t));
    std::copy_n(b.frame(t), n * 3, out.frame(t) + n * 3);
  }
  if (!a.confidence.empty() || !b.confidence.empty()) {
    out.confidence.assign(frames * 2 * n, static_cast<std::uint8_t>(Tracking::Tracked));
    for (std::size_t t = 0; t < frames; ++t) {
      if (!a.confidence.empty()) std::copy_n(a.confidence.data() + t * n, n, out.confidence.data() + t * 2 * n);
      if (!b.confidence.empty()) std::copy_n(b.confidence.data() + t * n, n, out.confidence.data() + t * 2 * n + n);
    }
  }
  return out;
}

Clip swap_dancers(const Clip& couple) {
  Clip a = dancer_of(couple, 0), b = dancer_of(couple, 1);
  Clip out = join_dancers(b, a, couple.name);
  out.source = couple.source;
  if (!out.source.partner_path.empty()) std::swap(out.source.path, out.source.partner_path);
  return out;
}

}  // namespace chor
