// What chor live's model does with a dancer (serve/live.hpp runs the
// stream; these decide the frames). Each mode hears the dancer's frames on
// the model's rate and skeleton, is asked for an answer to each input frame,
// and is ticked at the model's rate by the clock, for the frames it dances
// on its own:
//   partner  (a partner model): the dancer is the leader. The partner starts
//            from the first second, turned to face it, and answers each frame
//            as chor generate --partner-of does. A leader gone for the hold
//            time: the partner goes on alone, its leader standing where it
//            was last seen, until the leader comes back.
//   shadow   (a solo model): it dances beside the dancer, each frame drawn
//            after the dancer's latest, `follow` of the way to it; gone for
//            the hold time: it dances on alone.
//   respond  (a solo model, call and response): silent while the dancer
//            dances. When the dancer has been still (or gone) for the pause,
//            it continues the dancer's phrase from where the stillness
//            began, until the dancer moves again.
#pragma once
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "generate/generate.hpp"
#include "generate/settings.hpp"
#include "model/model.hpp"

namespace chor::serve {

enum class LiveMode { partner, respond, shadow };

// "partner", "respond" or "shadow"; ParameterError naming --mode otherwise.
LiveMode live_mode_from_name(const std::string& name);
std::string live_mode_name(LiveMode mode);

struct ModeOptions {
  double start_seconds = 1;  // partner, shadow: the dancer's first seconds the model starts from
  double hold_seconds = 2;   // partner, shadow: a dancer gone this long, the model goes on alone
  double pause_seconds = 2;  // respond: a dancer still (or gone) this long, the model answers
  double follow = 0.5;       // shadow: how far each of its frames is drawn to the dancer's (0-1)
};

// A dancer moving or still: the joints' mean speed over the last quarter second.
constexpr double kStillSpeed = 0.15;   // m/s: under this the dancer is still
constexpr double kMovingSpeed = 0.30;  // m/s: over this the dancer moves (a response stops)
constexpr double kRespondPrimeSeconds = 10;  // respond: the phrase it continues, at most

class LiveAnswer {
 public:
  virtual ~LiveAnswer() = default;
  // One dancer frame [joints * 3] on the model's rate and skeleton.
  virtual void dancer_frame(const float* positions) = 0;
  // The stream came back after a gap (the dancer left, or the sender restarted).
  virtual void resumed() {}
  // The frames [streams][joints * 3] that answer the input frame just taken, or null.
  virtual const float* answer() = 0;
  // A tick of the model's clock, the dancer's last frame `gone_s` ago (or none yet):
  // the frames it dances on its own now, or null.
  virtual const float* tick(double gone_s) = 0;
  // Phrases it has answered on its own (respond's responses; a partner's or shadow's spells alone).
  long spells() const { return spells_; }
  virtual int streams() const = 0;
  // Whether it has started dancing (a line for the terminal the first time).
  virtual bool started() const = 0;

 protected:
  long spells_ = 0;
};

// ParameterError for a mode the model cannot dance (partner with a solo model, respond or shadow with a partner).
std::unique_ptr<LiveAnswer> make_live_answer(const model::Model& model, const generate::Settings& settings,
                                             LiveMode mode, const ModeOptions& options);

}  // namespace chor::serve
