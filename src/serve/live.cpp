#include "serve/live.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "common/errors.hpp"
#include "generate/partner.hpp"

namespace chor::serve {

namespace {

double percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(std::lround(q * static_cast<double>(v.size() - 1)))];
}

constexpr double kPoll = 0.02;  // seconds a receive waits before the stop flag is looked at again
constexpr double kMaxGap = 0.5;  // seconds of leader missing that are not filled in, frame by frame

}  // namespace

nlohmann::json LiveReport::to_json() const {
  nlohmann::json latency = {{"frames", latency_ms.size()}, {"p50", nullptr}, {"p99", nullptr}, {"max", nullptr}};
  if (!latency_ms.empty()) {
    latency["p50"] = percentile(latency_ms, 0.5);
    latency["p99"] = percentile(latency_ms, 0.99);
    latency["max"] = *std::max_element(latency_ms.begin(), latency_ms.end());
  }
  return {{"format", "chor.live-stats"}, {"version", 1},         {"frames_in", in.frames},
          {"frames_out", frames_out},    {"dropped_in", in.dropped}, {"malformed_in", in.malformed},
          {"foreign_in", in.foreign},    {"seconds", seconds},   {"latency_ms", latency}};
}

LivePartner::LivePartner(const model::Model& model, const generate::Settings& settings, const LiveOptions& options)
    : model_(model), settings_(settings), options_(options), listener_(options.listen, model.skeleton),
      sender_(options.osc, "--osc"),
      start_frames_(std::max<std::size_t>(2, static_cast<std::size_t>(std::lround(options.start_seconds * model.fps)))) {
  if (!model.partner)
    throw ParameterError(fmt::format("{} is a solo model: chor live dances with a partner model (chor train --partner)",
                                     model.run.string()));
  settings_.validate();
  if (options.seconds && !(*options.seconds > 0))
    throw ParameterError(fmt::format("--seconds: {} is not above 0", *options.seconds));
  if (!(options.start_seconds > 0 && options.start_seconds <= 60))
    throw ParameterError(fmt::format("--start-seconds: {} is not above 0 and at most 60", options.start_seconds));
  leader_.name = "live";
  leader_.skeleton = model.skeleton;
  leader_.fps = model.fps;
}

LivePartner::~LivePartner() = default;

// One leader frame on the model's rate: the partner starts once the first
// second is in, then steps once for each.
void LivePartner::leader_frame(const float* positions) {
  const std::size_t values = model_.skeleton.size() * 3;
  ++leader_frames_;
  if (generator_) {
    generator_->extend_leader(positions);
  } else {
    leader_.positions.insert(leader_.positions.end(), positions, positions + values);
    if (leader_.frames() <= start_frames_) return;
    const Clip start = generate::facing_start(slice_frames(leader_, 0, start_frames_), start_frames_);
    generator_ = std::make_unique<generate::Generator>(model_, start, settings_, &leader_);
  }
  while (generator_->frames_left() > 0) {
    const std::vector<float>& next = generator_->next();
    latest_.assign(next.begin(), next.end());
  }
}

// An input frame at the sender's rate: the leader's frames on the model's
// rate it passes, each between it and the one before (linear), then its answer.
void LivePartner::take(const generate::ReceivedFrame& frame) {
  const std::size_t values = frame.positions.size();
  if (!before_) first_seconds_ = frame.seconds;
  const double fps = model_.fps;
  std::vector<float> at(values);
  for (;;) {
    double due = first_seconds_ + static_cast<double>(leader_frames_) / fps;  // the next leader frame's time
    if (due > frame.seconds + 1e-9) break;
    if (frame.seconds - due > kMaxGap) {  // a gap in the stream (or a clock that jumped): go on from here
      first_seconds_ += frame.seconds - due;
      due = frame.seconds;
    }
    const bool between = before_ && frame.seconds > before_->seconds && due > before_->seconds;
    const double w = between ? (due - before_->seconds) / (frame.seconds - before_->seconds) : 1.0;
    for (std::size_t i = 0; i < values; ++i)
      at[i] = static_cast<float>((1 - w) * (between ? before_->positions[i] : frame.positions[i]) + w * frame.positions[i]);
    leader_frame(at.data());
  }
  before_ = frame;
  if (latest_.empty()) return;  // the partner has not started
  const int streams = generator_->streams();
  for (int k = 0; k < streams; ++k)
    sender_.send_frame(frame.index, frame.seconds, k + 1, model_.skeleton, latest_.data() + k * values);
  ++report_.frames_out;
  report_.latency_ms.push_back(std::chrono::duration<double, std::milli>(generate::Clock::now() - frame.arrived).count());
}

LiveReport LivePartner::run(const std::atomic<bool>& stop, const std::function<void(const std::string&)>& say) {
  const auto began = generate::Clock::now();
  const auto elapsed = [&] { return std::chrono::duration<double>(generate::Clock::now() - began).count(); };
  bool said = false;
  while (!stop.load() && !(options_.seconds && elapsed() >= *options_.seconds)) {
    for (const generate::ReceivedFrame& f : listener_.receive(kPoll)) take(f);
    if (!said && generator_ && say) {
      said = true;
      say(fmt::format("the partner dances: {} leader frame(s) in, answering to {}", listener_.counts().frames,
                      sender_.target()));
    }
  }
  report_.in = listener_.counts();
  report_.seconds = elapsed();
  return report_;
}

}  // namespace chor::serve
