// chor live (issue 31): a partner model answers a leader streamed over OSC
// in real time. Each leader frame that arrives (generate/osc_receiver.hpp)
// is resampled onto the model's rate; once the first second is in, the
// partner starts from it turned to face the leader (generate::facing_start)
// and the Generator dances on, one step per model frame of the leader, with
// the settle steps and held hands of chor generate --partner-of. Every
// leader frame after the first second is answered with the partner's latest
// frame, under the leader frame's own index and time (variation K as
// /chor/vK), so a receiver can pair them. The latency of an answer runs
// from its leader frame's arrival to its send.
#pragma once
#include <atomic>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "generate/generate.hpp"
#include "generate/osc_receiver.hpp"
#include "generate/osc_sender.hpp"
#include "generate/settings.hpp"
#include "model/model.hpp"

namespace chor::serve {

struct LiveOptions {
  std::string listen = "9000";   // [HOST:]PORT
  std::string osc;               // HOST:PORT the answers go to
  std::optional<double> seconds; // none: until stopped
  double start_seconds = 1;      // the leader's time the partner's start is taken from
};

struct LiveReport {
  generate::OscInputCounts in;
  long frames_out = 0;
  std::vector<double> latency_ms;  // per answered frame
  double seconds = 0;              // how long it ran
  // {"frames_in", "frames_out", "dropped_in", "malformed_in", "foreign_in", "seconds",
  //  "latency_ms": {"p50", "p99", "max", "frames"}} (latencies null before any answer).
  nlohmann::json to_json() const;
};

class LivePartner {
 public:
  // ParameterError for a solo model, a bad --listen or --osc, or settings validate() refuses.
  LivePartner(const model::Model& model, const generate::Settings& settings, const LiveOptions& options);
  ~LivePartner();
  int port() const { return listener_.port(); }

  // Answers until `stop` is set or options.seconds have passed; `say` hears
  // one line when the partner starts.
  LiveReport run(const std::atomic<bool>& stop, const std::function<void(const std::string&)>& say = {});

 private:
  void take(const generate::ReceivedFrame& frame);
  void leader_frame(const float* positions);

  const model::Model& model_;
  generate::Settings settings_;
  LiveOptions options_;
  generate::OscListener listener_;
  generate::OscSender sender_;
  Clip leader_;                    // the leader on the model's rate so far
  std::size_t start_frames_;
  long leader_frames_ = 0;          // leader frames on the model's rate so far
  std::unique_ptr<generate::Generator> generator_;
  std::vector<float> latest_;      // the partners' latest frames [streams][joints * 3]
  std::optional<generate::ReceivedFrame> before_;  // the input frame before, for the resampling
  double first_seconds_ = 0;
  LiveReport report_;
};

}  // namespace chor::serve
