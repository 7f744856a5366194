// What ties a generated dancer to another, chosen once per generation from
// the model: nothing for a solo model; for a partner model (issue 16,
// model/partner_encoding.hpp) its leader, a recording it reads and never
// generates, on the model's skeleton and rate in the prime's world frame,
// its frame t at the time of the prime's frame t (the prime is the
// follower's first frames). The Generator asks it, in this order, what each
// prime row reads, how each sampled frame is pulled before it is decoded,
// what a frame re-encoded after the pulls and the settle filters holds, and
// what the leader's next frame reads as.
#pragma once
#include <cstddef>
#include <memory>
#include <vector>

#include "generate/partner_contact.hpp"
#include "generate/settings.hpp"
#include "model/model.hpp"
#include "motion/clip.hpp"
#include "motion/coordinates.hpp"

namespace chor::generate {

// How far a partner model's partner strays before it is drawn back, metres
// (Settings::reach, else the model's); 0: never, as for a solo model and a
// follower placed from its leader, which its own pull holds.
double partner_reach(const model::Model& model, const Settings& settings);

// Model frames are unnormalized throughout: [own values | what it reads of
// the leader], the network's read width (nn::ModelConfig::read_width).
class Coupling {
 public:
  virtual ~Coupling() = default;
  // Prime row t, its own values (the codec's) at its start, the follower
  // standing at `follower` (positions): the rest of what the network reads.
  virtual void prime_row(std::size_t t, const float* follower, float* row) const = 0;
  // Stream `stream`'s frame sampled for time t, to be decoded from `before`,
  // pulled as the coupling asks; true when the network must read it as the
  // pull put it (decoded, settled and re-encoded) rather than as sampled.
  virtual bool pull(std::size_t t, int stream, const StreamState& before, float* model_frame) const = 0;
  // Stream `stream`'s settled frame for time t (positions), its hands on the
  // leader's where it holds them (Settings::hold_hands, PartnerContact);
  // true when it moved a joint.
  virtual bool touch(std::size_t t, int stream, float* frame) = 0;
  // A frame for time t re-encoded from its decoded positions `frame`: the
  // coupling's own values put back as the network reads them.
  virtual void reencoded(std::size_t t, const float* frame, float* model_frame) const = 0;
  // The leader's frame t as the follower at `frame` sees it, after the
  // frame's own values; false when there is none (a solo model, or after the leader's last frame).
  virtual bool read_leader(std::size_t t, const float* frame, float* model_frame) const = 0;
  // Frames the partner can still dance after `generated` (the leader's
  // frames after them); -1: no limit (a solo model).
  virtual long frames_left(long generated) const = 0;
};

// What a movement vocabulary's decoder reads beside each frame (issue 32,
// compose.hpp): the code of the phrase it is dancing. Phrase k is the frames
// prime + kP .. prime + kP + P - 1; across each join between phrases the code
// goes linearly from one phrase's to the next over `join_frames`, centred on it.
struct ScoreCodes {
  int latent = 0, phrase_frames = 0, join_frames = 0;
  std::vector<float> z;  // [phrases, latent]
  std::size_t phrases() const { return latent > 0 ? z.size() / static_cast<std::size_t>(latent) : 0; }
  // The code [latent] the network reads to predict the score's frame `frame` (0: the first after the prime;
  // before it, the first phrase's; after the last, the last's). join_frames at most phrase_frames.
  void code_at(long frame, float* out) const;
};

// The coupling of `model` (decoded by `codec`) continuing `prime` beside
// `leader`, or dancing `codes` (a vocabulary's), which must outlive it.
// std::invalid_argument for a partner model without a leader, a solo model
// with one, or a leader not on the model's skeleton or not longer than the
// prime; for codes given any model but a vocabulary, none given one, or codes
// of another width than its condition; InputError naming config.json for a
// partner model's skeleton without hips (model::viewpoint_of).
std::unique_ptr<Coupling> coupling_of(const model::Model& model, const FrameCodec& codec, const Clip& prime,
                                      const Settings& settings, const Clip* leader, const ScoreCodes* codes = nullptr);

}  // namespace chor::generate
