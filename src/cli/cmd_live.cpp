// chor live: a model dances with a dancer streamed over OSC in real time
// (serve/live.hpp): a partner model answers its leader, a solo model
// responds to the dancer's pauses or shadows the dancer; --stats writes what
// came in, what went out and how long each answer took, when it ends
// (--seconds, SIGINT or SIGTERM).
#include <omp.h>

#include <atomic>
#include <csignal>
#include <cstdlib>
#include <filesystem>

#include <fmt/format.h>

#include "cli/commands.hpp"
#include "cli/motion_files.hpp"
#include "common/atomic_file.hpp"
#include "common/errors.hpp"
#include "model/model.hpp"
#include "serve/live.hpp"

namespace chor::cli {

namespace {

std::atomic<bool> stop_live{false};
void stop_on_signal(int) { stop_live.store(true); }

struct LiveArgs {
  std::string model, checkpoint = "best", stats, mode, input = "chor";
  serve::LiveOptions options;
  generate::Settings settings;
  bool quiet = false;
};

void run_live(const LiveArgs& a) {
  if (a.options.osc.empty()) throw ParameterError("--osc: give HOST:PORT to send the partner's frames to");
  // One thread unless told otherwise: a partner's step is too small to share, and on 2 cores a
  // second thread's wake-ups put a latency p99 of 8 ms where one thread alone gives 0.3 ms.
  if (!std::getenv("OMP_NUM_THREADS")) omp_set_num_threads(1);
  serve::LiveOptions options = a.options;
  if (!a.mode.empty()) options.mode = serve::live_mode_from_name(a.mode);
  options.input = generate::osc_layout_from_name(a.input);
  const model::Model model = model::load_run(a.model, a.checkpoint);
  serve::LiveSession live(model, a.settings, options);
  stop_live.store(false);
  std::signal(SIGINT, stop_on_signal);
  std::signal(SIGTERM, stop_on_signal);
  if (!a.quiet) {
    fmt::print(stderr, "chor live: {} ({}) listening on port {}, sending to {}{}\n", model.run.string(),
               serve::live_mode_name(live.mode()), live.port(),
               a.options.osc, a.options.seconds ? fmt::format(" for {:g} s", *a.options.seconds) : " (Ctrl-C stops it)");
  }
  const serve::LiveReport report =
      live.run(stop_live, [&](const std::string& line) { if (!a.quiet) fmt::print(stderr, "chor live: {}\n", line); });
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  const nlohmann::json stats = report.to_json();
  if (!a.stats.empty()) write_file_atomic(a.stats, stats.dump(1) + "\n");
  if (!a.quiet)
    fmt::print(stderr,
               "chor live: {} frame(s) in, {} answered, {} danced on its own, {} dropped, {} malformed, {} from "
               "another sender\n",
               report.in.frames, report.frames_out, report.frames_own, report.in.dropped, report.in.malformed,
               report.in.foreign);
}

}  // namespace

void add_live_command(CLI::App& app) {
  auto a = std::make_shared<LiveArgs>();
  CLI::App* cmd = app.add_subcommand("live", "Dance with a dancer streamed over OSC, in real time");
  cmd->add_option("--model", a->model, "Run folder: a partner model (chor train --partner) or a solo model")->required();
  cmd->add_option("--checkpoint", a->checkpoint, "best or latest")->capture_default_str()->check(CLI::IsMember({"best", "latest"}));
  cmd->add_option("--mode", a->mode,
                  "partner (a partner model answers its leader, frame by frame), respond (a solo model continues "
                  "the dancer's phrase when the dancer pauses, until the dancer moves again) or shadow (a solo "
                  "model dances beside the dancer, drawn to it); default: partner for a partner model, respond for "
                  "a solo one")
      ->check(CLI::IsMember({"partner", "respond", "shadow"}));
  cmd->add_option("--listen", a->options.listen,
                  "[HOST:]PORT to receive the dancer's frames on; the first sender holds the stream")
      ->capture_default_str();
  cmd->add_option("--input", a->input,
                  "What the frames look like: chor (chor replay, chor generate --osc: /chor/v1/frame and "
                  "/chor/v1/joint/NAME) or kinectv2-osc (the KinectV2-OSC bridge: /bodies/ID/joints/NAME, "
                  "one body held)")
      ->capture_default_str()
      ->check(CLI::IsMember({"chor", "kinectv2-osc"}));
  cmd->add_option("--joint-map", a->options.joint_map,
                  "JSON map of the model's joints from the input's, as chor import's ({\"SpineBase\": \"Hips\", "
                  "\"Neck\": [\"a\", \"b\"], ...}); default: the input's joints are the model's by name");
  cmd->add_option("--osc", a->options.osc, "HOST:PORT to send the partner's frames to, each under its leader frame's index")
      ->required();
  cmd->add_option("--seconds", a->options.seconds, "Stop after this many seconds (default: when stopped)");
  cmd->add_option("--start-seconds", a->options.modes.start_seconds,
                  "partner, shadow: seconds of the dancer the model starts from (a partner turned to face it), "
                  "before it answers")
      ->capture_default_str();
  cmd->add_option("--pause", a->options.modes.pause_seconds,
                  "respond: seconds the dancer is still (or gone) before the model continues the phrase")
      ->capture_default_str();
  cmd->add_option("--hold", a->options.modes.hold_seconds,
                  "partner, shadow: seconds a dancer who has left is waited for (the model holds), before it "
                  "dances on alone")
      ->capture_default_str();
  cmd->add_option("--follow", a->options.modes.follow,
                  "shadow: how far each of the model's frames is drawn to the dancer's, 0 (its own dance) to 1 "
                  "(the dancer's next frame as the model would draw it)")
      ->capture_default_str();
  cmd->add_option("--stats", a->stats,
                  "JSON file written when it ends: mode, frames_in, frames_out, frames_own, spells, dropped_in, "
                  "malformed_in, foreign_in and latency_ms (p50, p99, max: from a frame's arrival to its answer's "
                  "send)");
  add_settings_options(cmd, a->settings,
                       {"Dancers the model dances (each sent as /chor/vK)", "Seed of the sampling", "The partner"});
  cmd->add_flag("-q,--quiet", a->quiet, "No lines on stderr");
  cmd->callback([a] { run_live(*a); });
}

}  // namespace chor::cli
