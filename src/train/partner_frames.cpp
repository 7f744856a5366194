#include "train/partner_frames.hpp"

#include <algorithm>

#include <fmt/format.h>

#include "common/errors.hpp"
#include "motion/couple_clip.hpp"

namespace chor::train {

void leader_as_seen(const float* leader, std::size_t joints, const float* follower_root, float* out) {
  for (std::size_t j = 0; j < joints; ++j) {
    out[3 * j + 0] = leader[3 * j + 0] - follower_root[0];
    out[3 * j + 1] = leader[3 * j + 1];
    out[3 * j + 2] = leader[3 * j + 2] - follower_root[2];
  }
}

std::vector<float> partner_rows(const Clip& couple, const FrameCodec& codec, PartnerRoles roles,
                                const std::string& where) {
  const std::size_t n = couple.frames();
  if (n < 2) throw InputError(where, 0, couple.name, "a couple clip needs 2 frames or more for a partner model");
  const Clip leader = dancer_of(couple, roles.leader), follower = dancer_of(couple, 1 - roles.leader);
  const std::vector<float> own = codec.encode_clip(follower);
  const std::size_t c = static_cast<std::size_t>(codec.width()), joints = follower.joints(), k = 3 * joints;
  const std::size_t root = static_cast<std::size_t>(codec.root());
  std::vector<float> rows((n - 1) * (c + k), 0.f);
  for (std::size_t t = 0; t + 1 < n; ++t) {
    float* row = rows.data() + t * (c + k);
    std::copy_n(own.data() + t * c, c, row);
    if (!roles.leader_zeroed) leader_as_seen(leader.frame(t + 1), joints, follower.frame(t) + 3 * root, row + c);
  }
  return rows;
}

ModelFrames partner_frames(const Corpus& couples, Coordinates coords, PartnerRoles roles,
                           const std::string& corpus_path) {
  if (!is_couple(couples.skeleton))
    throw InputError(corpus_path, 0, "skeleton",
                     "a partner model trains on a corpus of couples (chor import --couples); this one has one dancer");
  const FrameCodec codec(coords, body_of_couple(couples.skeleton), corpus_path);
  ModelFrames out;
  out.condition = 3 * static_cast<int>(couples.skeleton.size() / 2);
  out.dims = codec.width() + out.condition;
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
