// chor live: a partner model answers a leader streamed over OSC in real time
// (serve/live.hpp); --stats writes what came in, what went out and how
// long each answer took, when it ends (--seconds, SIGINT or SIGTERM).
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
  std::string model, checkpoint = "best", stats;
  serve::LiveOptions options;
  generate::Settings settings;
  bool quiet = false;
};

void run_live(const LiveArgs& a) {
  if (a.options.osc.empty()) throw ParameterError("--osc: give HOST:PORT to send the partner's frames to");
  // One thread unless told otherwise: a partner's step is too small to share, and on 2 cores a
  // second thread's wake-ups put a latency p99 of 8 ms where one thread alone gives 0.3 ms.
  if (!std::getenv("OMP_NUM_THREADS")) omp_set_num_threads(1);
  const model::Model model = model::load_run(a.model, a.checkpoint);
  serve::LivePartner live(model, a.settings, a.options);
  stop_live.store(false);
  std::signal(SIGINT, stop_on_signal);
  std::signal(SIGTERM, stop_on_signal);
  if (!a.quiet) {
    fmt::print(stderr, "chor live: {} listening on port {}, answering to {}{}\n", model.run.string(), live.port(),
               a.options.osc, a.options.seconds ? fmt::format(" for {:g} s", *a.options.seconds) : " (Ctrl-C stops it)");
  }
  const serve::LiveReport report =
      live.run(stop_live, [&](const std::string& line) { if (!a.quiet) fmt::print(stderr, "chor live: {}\n", line); });
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  const nlohmann::json stats = report.to_json();
  if (!a.stats.empty()) write_file_atomic(a.stats, stats.dump(1) + "\n");
  if (!a.quiet)
    fmt::print(stderr, "chor live: {} frame(s) in, {} answered, {} dropped, {} malformed, {} from another sender\n",
               report.in.frames, report.frames_out, report.in.dropped, report.in.malformed, report.in.foreign);
}

}  // namespace

void add_live_command(CLI::App& app) {
  auto a = std::make_shared<LiveArgs>();
  CLI::App* cmd = app.add_subcommand("live", "Answer a leader streamed over OSC with a partner model, in real time");
  cmd->add_option("--model", a->model, "Run folder of a partner model (chor train --partner)")->required();
  cmd->add_option("--checkpoint", a->checkpoint, "best or latest")->capture_default_str()->check(CLI::IsMember({"best", "latest"}));
  cmd->add_option("--listen", a->options.listen,
                  "[HOST:]PORT to receive the leader's frames on, in chor's OSC format (chor replay, chor generate "
                  "--osc): /chor/v1/frame and /chor/v1/joint/NAME; the first sender holds the stream")
      ->capture_default_str();
  cmd->add_option("--osc", a->options.osc, "HOST:PORT to send the partner's frames to, each under its leader frame's index")
      ->required();
  cmd->add_option("--seconds", a->options.seconds, "Stop after this many seconds (default: when stopped)");
  cmd->add_option("--start-seconds", a->options.start_seconds,
                  "Seconds of the leader the partner's start is taken from (turned to face it), before it answers")
      ->capture_default_str();
  cmd->add_option("--stats", a->stats,
                  "JSON file written when it ends: frames_in, frames_out, dropped_in, malformed_in, foreign_in and "
                  "latency_ms (p50, p99, max: from a frame's arrival to its answer's send)");
  add_settings_options(cmd, a->settings,
                       {"Partners to dance (each sent as /chor/vK)", "Seed of the sampling", "The partner"});
  cmd->add_flag("-q,--quiet", a->quiet, "No lines on stderr");
  cmd->callback([a] { run_live(*a); });
}

}  // namespace chor::cli
