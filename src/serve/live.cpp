#include "serve/live.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "common/errors.hpp"

namespace chor::serve {

namespace {

constexpr double kPoll = 0.02;    // seconds a receive waits at most before the clock and the stop flag are looked at
constexpr double kMaxGap = 0.5;   // seconds of dancer missing that are not filled in, frame by frame
constexpr double kMaxLate = 0.25; // seconds the clock's own frames may fall behind before they skip ahead

double seconds_between(generate::Clock::time_point a, generate::Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

std::optional<JointMap> joint_map_of(const LiveOptions& o) {
  if (o.joint_map.empty()) return std::nullopt;
  return load_joint_map(o.joint_map);
}

}  // namespace

Skeleton live_input_skeleton(const model::Model& model, generate::OscLayout input, const JointMap* map) {
  if (map) {
    Skeleton s;
    for (const MappedJoint& m : map->targets)
      for (const std::string& name : m.sources)
        if (!s.find(name)) s.names.push_back(name), s.parents.push_back(s.names.size() == 1 ? -1 : 0);
    return s;
  }
  if (input == generate::OscLayout::chor) return model.skeleton;
  if (model.skeleton.names != kinect25_skeleton().names)
    throw ParameterError(fmt::format("--input kinectv2-osc: {} dances on {} joints, not Kinect25's: give --joint-map "
                                     "FILE.json from the bridge's joint names (SpineBase ... ThumbRight) to the model's",
                                     model.run.string(), model.skeleton.size()));
  return kinect25_skeleton();
}

nlohmann::json LiveReport::to_json() const {
  nlohmann::json latency = {{"frames", latency_ms.count()}, {"p50", nullptr}, {"p99", nullptr}, {"max", nullptr}};
  if (latency_ms.count() > 0) {
    latency["p50"] = latency_ms.percentile(0.5);
    latency["p99"] = latency_ms.percentile(0.99);
    latency["max"] = latency_ms.max();
  }
  return {{"format", "chor.live-stats"}, {"version", 2},          {"mode", live_mode_name(mode)},
          {"frames_in", in.frames},      {"frames_out", frames_out}, {"frames_own", frames_own},
          {"spells", spells},            {"dropped_in", in.dropped}, {"malformed_in", in.malformed},
          {"foreign_in", in.foreign},    {"seconds", seconds},     {"latency_ms", latency}};
}

LiveSession::LiveSession(const model::Model& model, const generate::Settings& settings, const LiveOptions& options)
    : LiveSession(model, settings, options, joint_map_of(options)) {}

LiveSession::LiveSession(const model::Model& model, const generate::Settings& settings, const LiveOptions& options,
                         const std::optional<JointMap>& map)
    : model_(model), mode_(options.mode.value_or(model.partner ? LiveMode::partner : LiveMode::respond)),
      options_(options), input_(live_input_skeleton(model, options.input, map ? &*map : nullptr)),
      listener_(options.listen, input_, "--listen", options.input),
      values_(model.skeleton.size() * 3) {
  if (!options.osc.empty()) sender_.emplace(options.osc, "--osc");
  settings.validate();
  if (options.seconds && !(*options.seconds > 0))
    throw ParameterError(fmt::format("--seconds: {} is not above 0", *options.seconds));
  answer_ = make_live_answer(model, settings, mode_, options.modes);
  if (map) retarget_.emplace(input_, options.joint_map, model.skeleton, *map);
  mapped_.resize(values_);
  before_.resize(values_);
  at_.resize(values_);
  report_.mode = mode_;
}

LiveSession::~LiveSession() = default;

void LiveSession::send(long index, double seconds, const float* frames) {
  for (int k = 0; sender_ && k < answer_->streams(); ++k)
    sender_->send_frame(index, seconds, k + 1, model_.skeleton, frames + static_cast<std::size_t>(k) * values_);
  last_index_ = std::max(last_index_, index);
  last_seconds_ = seconds;
}

// An input frame: the model's frames it passes, each between it and the one
// before (linear), go to the mode; then the mode's answer, if it has one.
void LiveSession::take(const generate::ReceivedFrame& frame) {
  if (retarget_) retarget_->apply(frame.positions.data(), mapped_.data());
  else std::copy(frame.positions.begin(), frame.positions.end(), mapped_.begin());
  // A gap (the dancer left, a sender started again, a clock that jumped) is not filled in: the stream goes on from here.
  const bool gap = have_before_ && (seconds_between(last_arrival_, frame.arrived) > kMaxGap ||
                                    frame.seconds <= before_seconds_ || frame.seconds - next_due_ > kMaxGap);
  if (gap) answer_->resumed();
  if (!have_before_ || gap) next_due_ = frame.seconds, have_before_ = false;
  const double step = 1.0 / model_.fps;
  for (; next_due_ <= frame.seconds + 1e-9; next_due_ += step) {
    if (!have_before_) {
      answer_->dancer_frame(mapped_.data());
      continue;
    }
    const float w = static_cast<float>((next_due_ - before_seconds_) / (frame.seconds - before_seconds_));
    for (std::size_t i = 0; i < values_; ++i) at_[i] = before_[i] + w * (mapped_[i] - before_[i]);
    answer_->dancer_frame(at_.data());
  }
  std::swap(before_, mapped_);
  have_before_ = true;
  before_seconds_ = frame.seconds;
  last_arrival_ = frame.arrived;
  const float* answer = answer_->answer();
  if (answer) {
    send(frame.index, frame.seconds, answer);
    ++report_.frames_out;
    report_.latency_ms.add(std::chrono::duration<double, std::milli>(generate::Clock::now() - frame.arrived).count());
  }
  if (watcher_) watcher_({frame.index, frame.seconds, before_.data(), answer, answer_->streams()});
}

// The model's clock: a frame of its own, if the mode dances one now.
void LiveSession::tick() {
  const double gone = have_before_ ? seconds_between(last_arrival_, generate::Clock::now()) : INFINITY;
  const float* own = answer_->tick(gone);
  if (!own) return;
  const long index = last_index_ + 1;
  const double seconds = last_seconds_ + 1.0 / model_.fps;
  send(index, seconds, own);
  ++report_.frames_own;
  if (watcher_) watcher_({index, seconds, nullptr, own, answer_->streams()});
}

LiveReport LiveSession::run(const std::atomic<bool>& stop, const std::function<void(const std::string&)>& say) {
  const auto began = generate::Clock::now();
  const auto step = std::chrono::duration_cast<generate::Clock::duration>(std::chrono::duration<double>(1.0 / model_.fps));
  next_tick_ = began + step;
  bool said = false;
  for (;;) {
    const auto now = generate::Clock::now();
    if (stop.load() || (options_.seconds && seconds_between(began, now) >= *options_.seconds)) break;
    const double wait = std::clamp(seconds_between(now, next_tick_), 0.0, kPoll);
    for (const generate::ReceivedFrame& f : listener_.receive(wait)) take(f);
    if (seconds_between(next_tick_, generate::Clock::now()) > kMaxLate) next_tick_ = generate::Clock::now();
    while (generate::Clock::now() >= next_tick_) {
      tick();
      next_tick_ += step;
    }
    if (!said && answer_->started() && say) {
      said = true;
      say(fmt::format("the model dances ({}): {} frame(s) in, sending to {}", live_mode_name(mode_),
                      listener_.counts().frames, sender_ ? sender_->target() : "nowhere"));
    }
  }
  report_.in = listener_.counts();
  report_.spells = answer_->spells();
  report_.seconds = seconds_between(began, generate::Clock::now());
  return report_;
}

}  // namespace chor::serve
