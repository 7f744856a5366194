#include "train/partner_frames.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

#include "common/errors.hpp"
#include "motion/couple_clip.hpp"

namespace chor::train {

using model::anchor_of;
using model::floor_offset;
using model::leader_as_seen;
using model::own_width;
using model::Viewpoint;
using model::viewpoint_of;
using model::with_leader_step;

double couple_reach(const Corpus& couples) {
  // Each dancer's root in a couple's frame: A's joints, then B's (couple_clip.hpp).
  const Skeleton body = body_of_couple(couples.skeleton);
  const std::size_t a = 3 * static_cast<std::size_t>(root_joint(body)), b = a + 3 * body.size();
  std::vector<double> apart;
  for (const CorpusClip& cc : couples.clips) {
    if (cc.split != Split::Train) continue;
    for (std::size_t t = 0; t < cc.clip.frames(); ++t) {
      const float* f = cc.clip.frame(t);
      apart.push_back(std::hypot(f[a] - f[b], f[a + 2] - f[b + 2]));
    }
  }
  if (apart.empty()) return 0;
  const auto at = apart.begin() + static_cast<std::ptrdiff_t>(kReachQuantile * static_cast<double>(apart.size() - 1));
  std::nth_element(apart.begin(), at, apart.end());
  return *at;
}

std::vector<float> partner_rows(const Clip& couple, const FrameCodec& codec, PartnerRoles roles,
                                const std::string& where) {
  const std::size_t n = couple.frames();
  if (n < 2) throw InputError(where, 0, couple.name, "a couple clip needs 2 frames or more for a partner model");
  const Clip leader = dancer_of(couple, roles.leader), follower = dancer_of(couple, 1 - roles.leader);
  const std::vector<float> own = codec.encode_clip(follower);
  const std::size_t c = static_cast<std::size_t>(codec.width()), k = 3 * follower.joints();
  const std::size_t w = static_cast<std::size_t>(own_width(codec, roles.root_from_leader));
  const Viewpoint view = viewpoint_of(follower.skeleton, where);
  std::vector<float> rows((n - 1) * (w + k), 0.f);
  for (std::size_t t = 0; t + 1 < n; ++t) {
    float* row = rows.data() + t * (w + k);
    std::copy_n(own.data() + t * c, c, row);
    if (roles.velocity_from_leader && !roles.leader_zeroed) with_leader_step(codec.root(), leader, t, -1.f, row);
    if (roles.root_from_leader)
      floor_offset(follower.frame(t) + 3 * codec.root(), anchor_of(leader, t, roles.leader_zeroed), row + c);
    if (!roles.leader_zeroed) leader_as_seen(view, leader.frame(t + 1), follower.frame(t), row + w);
  }
  return rows;
}

Skeleton partner_body(const Corpus& couples, const std::string& corpus_path) {
  if (!is_couple(couples.skeleton))
    throw InputError(corpus_path, 0, "skeleton",
                     "a partner model trains on a corpus of couples (chor import --couples); this one has one dancer");
  return body_of_couple(couples.skeleton);
}

ModelFrames partner_frames(const Corpus& couples, Coordinates coords, PartnerRoles roles,
                           const std::string& corpus_path) {
  const FrameCodec codec(coords, partner_body(couples, corpus_path), corpus_path);
  if ((roles.root_from_leader || roles.velocity_from_leader) && !root_relative(coords))
    throw std::logic_error("partner_frames: a follower placed from or moving with its leader needs root-relative "
                           "coordinates");
  ModelFrames out;
  out.condition = 3 * static_cast<int>(couples.skeleton.size() / 2);
  out.dims = own_width(codec, roles.root_from_leader) + out.condition;
  for (const CorpusClip& cc : couples.clips) {
    auto rows = std::make_shared<const std::vector<float>>(partner_rows(cc.clip, codec, roles, corpus_path));
    out.entries.push_back({cc.clip.name, cc.split, *rows, rows});
  }
  out.normalization = training_normalization(out);
  return out;
}

Corpus dancers_corpus(const Corpus& couples) {
  Corpus out = couples;
  out.clips.clear();
  out.skeleton = body_of_couple(couples.skeleton);
  const std::string suffix = "-couple";
  if (out.skeleton_name.ends_with(suffix)) out.skeleton_name.resize(out.skeleton_name.size() - suffix.size());
  for (const CorpusClip& cc : couples.clips)
    for (int d = 0; d < 2; ++d) out.clips.push_back({dancer_of(cc.clip, d), cc.split, cc.source_begin, cc.source_end});
  out.normalization = compute_normalization(out);
  return out;
}

}  // namespace chor::train
