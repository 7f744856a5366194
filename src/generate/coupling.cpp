#include "generate/coupling.hpp"

#include <algorithm>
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

std::unique_ptr<Coupling> coupling_of(const model::Model& model, const FrameCodec& codec, const Clip& prime,
                                      const Settings& settings, const Clip* leader) {
  if (model.partner.has_value() != (leader != nullptr))
    throw std::invalid_argument("Generator: a partner model needs a leader, a solo model takes none");
  if (!leader) return std::make_unique<Solo>();
  if (!leader->skeleton.same_joints(model.skeleton) || leader->frames() <= prime.frames())
    throw std::invalid_argument("Generator: the leader must be on the model's skeleton and longer than the prime");
  return std::make_unique<Partner>(model, codec, *leader, prime.frames(), partner_reach(model, settings),
                                   settings.hold_hands, settings.variations);
}

}  // namespace chor::generate
