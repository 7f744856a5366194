// chor live (issue 31): a model dances with a dancer streamed over OSC in
// real time. Each frame that arrives (generate/osc_receiver.hpp: chor's own
// format, or the KinectV2-OSC bridge's joints) is mapped onto the model's
// skeleton (a joint map, as chor import's) and resampled onto the model's
// rate; the mode (serve/live_modes.hpp: partner, respond, shadow) hears those
// frames and says what to send. An answer to an input frame goes out under
// that frame's index and time (variation K as /chor/vK), so a receiver can
// pair them; frames the model dances on its own (alone, or responding) go
// out at the model's rate, numbered on from the last index sent. The
// latency of an answer runs from its input frame's arrival to its send.
#pragma once
#include <atomic>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "generate/osc_receiver.hpp"
#include "generate/osc_sender.hpp"
#include "generate/settings.hpp"
#include "model/model.hpp"
#include "motion/retarget.hpp"
#include "serve/latency_histogram.hpp"
#include "serve/live_modes.hpp"

namespace chor::serve {

struct LiveOptions {
  std::string listen = "9000";    // [HOST:]PORT
  std::string osc;                // HOST:PORT the answers go to; empty: none sent (a watcher sees them)
  std::optional<double> seconds;  // none: until stopped
  std::optional<LiveMode> mode;   // none: partner for a partner model, respond for a solo one
  ModeOptions modes;
  generate::OscLayout input = generate::OscLayout::chor;
  std::string joint_map;          // a JSON file: the model's joints from the input's (chor import's form); none: by name
};

// What chor live took and sent at one moment, for a watcher (the studio's Live panel).
struct LiveMoment {
  long index = 0;
  double seconds = 0;
  const float* dancer = nullptr;  // [joints * 3] the input frame on the model's skeleton; null: a frame of the model's own
  const float* model = nullptr;   // [streams][joints * 3] the model's frames sent, or null (none)
  int streams = 0;
};
using LiveWatcher = std::function<void(const LiveMoment&)>;

struct LiveReport {
  LiveMode mode = LiveMode::partner;
  generate::OscInputCounts in;
  long frames_out = 0;             // input frames answered
  long frames_own = 0;             // frames the model danced on its own: alone, or responding
  long spells = 0;                 // respond: responses; partner and shadow: spells alone
  LatencyHistogram latency_ms;     // per answered frame, from its arrival to its answer sent
  double seconds = 0;              // how long it ran
  // {"format": "chor.live-stats", "version": 2, "mode", "frames_in", "frames_out", "frames_own", "spells",
  //  "dropped_in", "malformed_in", "foreign_in", "seconds", "latency_ms": {"p50", "p99", "max", "frames"}}
  // (latencies null before any answer).
  nlohmann::json to_json() const;
};

class LiveSession {
 public:
  // ParameterError for a mode the model cannot dance, a bad --listen or --osc, an input
  // that cannot be put on the model's skeleton, or settings validate() refuses; InputError
  // for a joint map file that is not one.
  LiveSession(const model::Model& model, const generate::Settings& settings, const LiveOptions& options);
  ~LiveSession();
  int port() const { return listener_.port(); }
  LiveMode mode() const { return mode_; }
  // Told of every input frame taken and every frame sent, on run()'s thread.
  void watch(LiveWatcher watcher) { watcher_ = std::move(watcher); }

  // Dances until `stop` is set or options.seconds have passed; `say` hears
  // one line when the model starts.
  LiveReport run(const std::atomic<bool>& stop, const std::function<void(const std::string&)>& say = {});

 private:
  LiveSession(const model::Model& model, const generate::Settings& settings, const LiveOptions& options,
              const std::optional<JointMap>& map);
  void take(const generate::ReceivedFrame& frame);
  void tick();
  void send(long index, double seconds, const float* frames);

  const model::Model& model_;
  LiveMode mode_;
  LiveOptions options_;
  Skeleton input_;                          // the skeleton the input's frames come on (live_input_skeleton)
  std::optional<FrameRetarget> retarget_;  // the input's joints onto the model's, unless they are its own
  generate::OscListener listener_;
  std::optional<generate::OscSender> sender_;
  std::unique_ptr<LiveAnswer> answer_;
  std::size_t values_;
  // The resampling onto the model's rate: the input frame before (mapped), and the next model frame's time.
  std::vector<float> mapped_, before_, at_;
  bool have_before_ = false;
  double before_seconds_ = 0, next_due_ = 0;
  generate::Clock::time_point last_arrival_, next_tick_;
  long last_index_ = -1;   // the last index sent
  double last_seconds_ = 0;  // and its time
  LiveWatcher watcher_;
  LiveReport report_;
};

// The skeleton the input's frames come on: the joint map's sources, else
// Kinect25 for the Kinect bridge, else the model's own.
Skeleton live_input_skeleton(const model::Model& model, generate::OscLayout input, const JointMap* map);

}  // namespace chor::serve
