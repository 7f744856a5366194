#include "serve/live_modes.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "common/errors.hpp"
#include "generate/partner.hpp"

namespace chor::serve {

LiveMode live_mode_from_name(const std::string& name) {
  if (name == "partner") return LiveMode::partner;
  if (name == "respond") return LiveMode::respond;
  if (name == "shadow") return LiveMode::shadow;
  throw ParameterError(fmt::format("--mode: '{}' is not a mode: give partner, respond or shadow", name));
}

std::string live_mode_name(LiveMode mode) {
  switch (mode) {
    case LiveMode::partner: return "partner";
    case LiveMode::respond: return "respond";
    case LiveMode::shadow: return "shadow";
  }
  return "?";
}

namespace {

// The dancer's frames as they come: a clip on the model's skeleton, at its rate.
Clip live_clip(const model::Model& model) {
  Clip c;
  c.name = "live";
  c.skeleton = model.skeleton;
  c.fps = model.fps;
  return c;
}

void push_frame(Clip& clip, const float* p) { clip.positions.insert(clip.positions.end(), p, p + clip.joints() * 3); }

// Keeps the last `frames`, now and then (so that a push costs what it did).
void keep_last(Clip& clip, std::size_t frames) {
  if (clip.frames() > 2 * frames)
    clip.positions.erase(clip.positions.begin(), clip.positions.end() - static_cast<std::ptrdiff_t>(frames * clip.joints() * 3));
}

std::size_t frames_of(double seconds, double fps) {
  return std::max<std::size_t>(generate::kMinPrimeFrames, static_cast<std::size_t>(std::lround(seconds * fps)));
}

class PartnerAnswer final : public LiveAnswer {
 public:
  PartnerAnswer(const model::Model& model, const generate::Settings& settings, const ModeOptions& o)
      : model_(model), settings_(settings), options_(o), start_(live_clip(model)), start_frames_(frames_of(o.start_seconds, model.fps)) {}

  void dancer_frame(const float* p) override {
    last_.assign(p, p + model_.skeleton.size() * 3);
    alone_ = false;
    if (generator_) {
      generator_->extend_leader(p);
      return step();
    }
    push_frame(start_, p);
    if (start_.frames() <= start_frames_) return;
    const Clip start = generate::facing_start(slice_frames(start_, 0, start_frames_), start_frames_);
    generator_ = std::make_unique<generate::Generator>(model_, start, settings_, &start_);
    start_.positions.clear();
    step();
  }
  const float* answer() override { return latest_.empty() ? nullptr : latest_.data(); }
  const float* tick(double gone_s) override {
    if (!generator_ || gone_s < options_.hold_seconds) return nullptr;
    if (!alone_) alone_ = true, ++spells_;
    generator_->extend_leader(last_.data());  // the leader stands where it was last seen
    step();
    return latest_.data();
  }
  int streams() const override { return settings_.variations; }
  bool started() const override { return generator_ != nullptr; }

 private:
  // The partner dances up to its leader's latest frame.
  void step() {
    while (generator_->frames_left() > 0) {
      const std::vector<float>& next = generator_->next();
      latest_.assign(next.begin(), next.end());
    }
  }

  const model::Model& model_;
  generate::Settings settings_;
  ModeOptions options_;
  Clip start_;  // the leader's first frames, until the partner starts
  std::size_t start_frames_;
  std::unique_ptr<generate::Generator> generator_;
  std::vector<float> latest_, last_;  // the partners' latest frames; the leader's last
  bool alone_ = false;
};

class ShadowAnswer final : public LiveAnswer {
 public:
  ShadowAnswer(const model::Model& model, const generate::Settings& settings, const ModeOptions& o)
      : model_(model), settings_(settings), options_(o), start_(live_clip(model)), start_frames_(frames_of(o.start_seconds, model.fps)) {}

  void dancer_frame(const float* p) override {
    alone_ = false;
    if (generator_) {
      generator_->observe(p, options_.follow);
      latest_ = &generator_->next();
      return;
    }
    push_frame(start_, p);
    if (start_.frames() < start_frames_) return;
    generator_ = std::make_unique<generate::Generator>(model_, start_, settings_);
    start_.positions.clear();
    latest_ = &generator_->next();
  }
  const float* answer() override { return latest_ ? latest_->data() : nullptr; }
  const float* tick(double gone_s) override {
    if (!generator_ || gone_s < options_.hold_seconds) return nullptr;
    if (!alone_) alone_ = true, ++spells_;
    latest_ = &generator_->next();
    return latest_->data();
  }
  int streams() const override { return settings_.variations; }
  bool started() const override { return generator_ != nullptr; }

 private:
  const model::Model& model_;
  generate::Settings settings_;
  ModeOptions options_;
  Clip start_;
  std::size_t start_frames_;
  std::unique_ptr<generate::Generator> generator_;
  const std::vector<float>* latest_ = nullptr;  // the generator's latest frames
  bool alone_ = false;
};

class RespondAnswer final : public LiveAnswer {
 public:
  RespondAnswer(const model::Model& model, const generate::Settings& settings, const ModeOptions& o)
      : model_(model), settings_(settings), options_(o), history_(live_clip(model)),
        pause_frames_(frames_of(o.pause_seconds, model.fps)),
        span_(std::max<std::size_t>(1, static_cast<std::size_t>(std::lround(model.fps / 4)))),
        keep_(frames_of(kRespondPrimeSeconds + o.pause_seconds + 1, model.fps)) {}

  void dancer_frame(const float* p) override {
    push_frame(history_, p);
    keep_last(history_, keep_);
    const double speed = recent_speed();
    if (speed > kMovingSpeed) generator_.reset();  // the dancer dances again: the model listens
    still_ = speed < kStillSpeed ? still_ + 1 : 0;
    if (!generator_ && still_ >= pause_frames_) respond(history_.frames() - still_);
  }
  void resumed() override {
    generator_.reset();
    history_.positions.clear();
    still_ = 0;
  }
  const float* answer() override { return nullptr; }  // silent while the dancer dances
  const float* tick(double gone_s) override {
    if (!generator_ && gone_s >= options_.pause_seconds) respond(history_.frames() - std::min(still_, history_.frames()));
    if (!generator_) return nullptr;
    return generator_->next().data();
  }
  int streams() const override { return settings_.variations; }
  bool started() const override { return spells_ > 0; }

 private:
  // The joints' mean speed over the last span_ frames (m/s); 0 before there are that many.
  double recent_speed() const {
    const std::size_t n = history_.frames();
    if (n <= span_) return 0;
    const float *now = history_.frame(n - 1), *then = history_.frame(n - 1 - span_);
    const std::size_t joints = model_.skeleton.size();
    double sum = 0;
    for (std::size_t j = 0; j < joints; ++j)
      sum += std::hypot(now[3 * j] - then[3 * j], now[3 * j + 1] - then[3 * j + 1], now[3 * j + 2] - then[3 * j + 2]);
    return sum / static_cast<double>(joints) * model_.fps / static_cast<double>(span_);
  }
  // The model continues the phrase that ends at frame `end` of the history (the whole history if that is too short).
  void respond(std::size_t end) {
    if (end < generate::kMinPrimeFrames) end = history_.frames();
    if (end < generate::kMinPrimeFrames) return;
    const std::size_t cap = frames_of(kRespondPrimeSeconds, model_.fps);
    generator_ = std::make_unique<generate::Generator>(model_, slice_frames(history_, end > cap ? end - cap : 0, end), settings_);
    ++spells_;
  }

  const model::Model& model_;
  generate::Settings settings_;
  ModeOptions options_;
  Clip history_;  // the dancer's latest frames, enough for a phrase and its pause
  std::size_t pause_frames_, span_, keep_;
  std::size_t still_ = 0;  // frames the dancer has been still for
  std::unique_ptr<generate::Generator> generator_;  // while it responds
};

}  // namespace

std::unique_ptr<LiveAnswer> make_live_answer(const model::Model& model, const generate::Settings& settings,
                                             LiveMode mode, const ModeOptions& o) {
  const std::string run = model.run.string();
  if (mode == LiveMode::partner && !model.partner)
    throw ParameterError(fmt::format("{} is a solo model: chor live dances with a partner model (chor train --partner) "
                                     "in --mode partner; a solo model dances --mode respond or --mode shadow",
                                     run));
  if (mode != LiveMode::partner && model.partner)
    throw ParameterError(fmt::format("{} is a partner model: it dances --mode partner, answering a leader; --mode {} "
                                     "needs a solo model",
                                     run, live_mode_name(mode)));
  if (!(o.start_seconds > 0 && o.start_seconds <= 60))
    throw ParameterError(fmt::format("--start-seconds: {} is not above 0 and at most 60", o.start_seconds));
  if (!(o.hold_seconds > 0 && o.hold_seconds <= 3600))
    throw ParameterError(fmt::format("--hold: {} is not above 0 and at most 3600 seconds", o.hold_seconds));
  if (!(o.pause_seconds > 0 && o.pause_seconds <= 600))
    throw ParameterError(fmt::format("--pause: {} is not above 0 and at most 600 seconds", o.pause_seconds));
  if (!(o.follow >= 0 && o.follow <= 1)) throw ParameterError(fmt::format("--follow: {} is not from 0 to 1", o.follow));
  switch (mode) {
    case LiveMode::partner: return std::make_unique<PartnerAnswer>(model, settings, o);
    case LiveMode::shadow: return std::make_unique<ShadowAnswer>(model, settings, o);
    case LiveMode::respond: return std::make_unique<RespondAnswer>(model, settings, o);
  }
  return nullptr;
}

}  // namespace chor::serve
