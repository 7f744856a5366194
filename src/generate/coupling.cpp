#include "generate/coupling.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "model/partner_encoding.hpp"

namespace chor::generate {

namespace {

// A solo model dances alone: it reads nothing more and is never pulled.
class Solo final : public Coupling {
 public:
  void prime_row(std::size_t, const float*, float*) const override {}
  bool pull(std::size_t, int, const StreamState&, float*) const override { return false; }
  bool touch(std::size_t, int, float*) override { return false; }
  void reencoded(std::size_t, const float*, float*) const override {}
  bool read_leader(std::size_t, const float*, float*) const override { return false; }
  long frames_left(long) const override { return -1; }
};

// A vocabulary's decoder reads the code of the phrase it dances, and dances the score's frames.
class Score final : public Coupling {
 public:
  Score(const ScoreCodes& codes, int own, std::size_t prime_frames) : codes_(codes), own_(own), prime_(prime_frames) {}
  void prime_row(std::size_t t, const float*, float* row) const override { read(t + 1, row); }
  bool pull(std::size_t, int, const StreamState&, float*) const override { return false; }
  bool touch(std::size_t, int, float*) override { return false; }
  void reencoded(std::size_t, const float*, float*) const override {}
  // Called with the time of the frame predicted next, as a partner's leader's next frame is read.
  bool read_leader(std::size_t t, const float*, float* model_frame) const override {
    read(t, model_frame);
    return true;
  }
  long frames_left(long generated) const override {
    return static_cast<long>(codes_.phrases()) * codes_.phrase_frames - generated;
  }

 private:
  // The code that predicts the frame at time t (the prime's frames first): that of the phrase it belongs to.
  void read(std::size_t t, float* row) const {
    codes_.code_at(static_cast<long>(t) - static_cast<long>(prime_), row + own_);
  }
  const ScoreCodes& codes_;
  int own_;
  std::size_t prime_;
};

// A partner model's follower beside its leader, in the roles it was trained in.
class Partner final : public Coupling {
 public:
  Partner(const model::Model& model, const FrameCodec& codec, const Clip& leader, std::size_t prime_frames,
          double reach, bool hold_hands, int streams)
      : roles_(*model.partner), root_(codec.root()), codec_width_(codec.width()),
        own_(model.network.layout.config.input), read_(model.network.layout.config.read_width()),
        leader_(leader), view_(model::viewpoint_of(model.skeleton, (model.run / "config.json").string())),
        prime_frames_(prime_frames), reach_(reach) {
    if (hold_hands && PartnerContact(model.skeleton).usable()) contact_.assign(streams, PartnerContact(model.skeleton));
  }

  void prime_row(std::size_t t, const float* follower, float* row) const override {
    see_leader(t + 1, follower, row);
    if (roles_.root_from_leader) model::floor_offset(follower + 3 * root_, anchor(t), row + codec_width_);
    if (roles_.velocity_from_leader) model::with_leader_step(root_, leader_, t, -1.f, row);
  }

  bool pull(std::size_t t, int stream, const StreamState& before, float* f) const override {
    if (roles_.velocity_from_leader) model::with_leader_step(root_, leader_, t, 1.f, f);
    if (roles_.root_from_leader) model::pull_to_offset(root_, before.root, anchor(t), f + codec_width_, f);
    const bool drawn_back = reach_ > 0 && model::pull_within_reach(root_, before.root, anchor(t), reach_, f);
    bool stepped = false;
    if (!contact_.empty() && t < leader_.frames()) {
      // Out of the leader's body and toward the hands it holds: a step of the root, as the reach's.
      const std::array<double, 2> step = contact_[stream].step(leader_.frame(t));
      stepped = step[0] != 0 || step[1] != 0;
      f[3 * root_] += static_cast<float>(step[0]);
      f[3 * root_ + 2] += static_cast<float>(step[1]);
    }
    // A follower placed from its leader, or drawn back to it, reads where the pull put it.
    return roles_.root_from_leader || drawn_back || stepped;
  }

  bool touch(std::size_t t, int stream, float* frame) override {
    return !contact_.empty() && t < leader_.frames() && contact_[stream].hold(leader_.frame(t), frame);
  }

  void reencoded(std::size_t t, const float* frame, float* f) const override {
    if (roles_.root_from_leader) model::floor_offset(frame + 3 * root_, anchor(t), f + codec_width_);
    if (roles_.velocity_from_leader) model::with_leader_step(root_, leader_, t, -1.f, f);
  }

  bool read_leader(std::size_t t, const float* frame, float* f) const override {
    if (t >= leader_.frames()) return false;
    see_leader(t, frame, f);
    return true;
  }

  long frames_left(long generated) const override {
    return static_cast<long>(leader_.frames() - prime_frames_) - generated;
  }

 private:
  // What a follower placed from its leader stands relative to in frame t (model::anchor_of).
  const float* anchor(std::size_t t) const { return model::anchor_of(leader_, t, roles_.leader_zeroed); }
  // The leader's frame t as the follower at `follower` (positions) sees it, after the row's own values.
  void see_leader(std::size_t t, const float* follower, float* row) const {
    float* seen = row + own_;
    if (roles_.leader_zeroed) std::fill(seen, row + read_, 0.f);
    else model::leader_as_seen(view_, leader_.frame(t), follower, seen);
  }

  model::PartnerRoles roles_;  // the model's (velocity_from_leader off for baseline 1)
  int root_, codec_width_;  // the root joint; the codec's values in a frame (before a placed follower's offset)
  int own_, read_;          // the model's own values in a frame; and with the leader's after them
  const Clip& leader_;
  model::Viewpoint view_;   // where the follower sees the leader from
  std::size_t prime_frames_;
  double reach_;            // 0: it strays as it samples
  std::vector<PartnerContact> contact_;  // per stream, with Settings::hold_hands
};

}  // namespace

double partner_reach(const model::Model& model, const Settings& settings) {
  // A follower placed from its leader is held by its own pull (model::pull_to_offset).
  if (!model.partner || model.partner->root_from_leader) return 0;
  return settings.reach.value_or(model.partner->reach_m);
}

void ScoreCodes::code_at(long frame, float* out) const {
  const long n = static_cast<long>(phrases()), P = phrase_frames;
  const std::size_t Z = static_cast<std::size_t>(latent);
  const long i = std::clamp(frame, 0L, n * P - 1);
  const long join = (i + P / 2) / P * P;                 // the nearest join between phrases
  const double half = 0.5 * join_frames;
  const float* here = z.data() + static_cast<std::size_t>(std::min(i / P, n - 1)) * Z;
  if (join <= 0 || join >= n * P || std::abs(static_cast<double>(i - join) + 0.5) >= half) {
    std::copy_n(here, Z, out);
    return;
  }
  const float* before = z.data() + static_cast<std::size_t>(join / P - 1) * Z;
  const float* after = before + Z;
  const float w = static_cast<float>((static_cast<double>(i - join) + 0.5 + half) / (2 * half));
  for (std::size_t j = 0; j < Z; ++j) out[j] = before[j] + w * (after[j] - before[j]);
}

std::unique_ptr<Coupling> coupling_of(const model::Model& model, const FrameCodec& codec, const Clip& prime,
                                      const Settings& settings, const Clip* leader, const ScoreCodes* codes) {
  if (model.vocabulary.has_value() != (codes != nullptr))
    throw std::invalid_argument("Generator: a vocabulary dances a score's codes, and only a vocabulary does");
  if (codes) {
    if (leader || codes->latent != model.network.layout.config.condition || codes->phrases() == 0)
      throw std::invalid_argument("Generator: a score's codes must be the vocabulary's width, and a score no leader");
    return std::make_unique<Score>(*codes, model.network.layout.config.input, prime.frames());
  }
  if (model.partner.has_value() != (leader != nullptr))
    throw std::invalid_argument("Generator: a partner model needs a leader, a solo model takes none");
  if (!leader) return std::make_unique<Solo>();
  if (!leader->skeleton.same_joints(model.skeleton) || leader->frames() <= prime.frames())
    throw std::invalid_argument("Generator: the leader must be on the model's skeleton and longer than the prime");
  return std::make_unique<Partner>(model, codec, *leader, prime.frames(), partner_reach(model, settings),
                                   settings.hold_hands, settings.variations);
}

}  // namespace chor::generate
