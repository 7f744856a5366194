// chor replay: a recording played over OSC in real time, in the format chor
// generate --stream --osc sends (generate/osc_sender.hpp), on Kinect25 as
// chor import puts it. A test source for a live rig (chor live, a patch in
// Max or Pure Data) and a way to drive one from any take.
#include <chrono>
#include <cmath>
#include <cstdint>
#include <optional>
#include <random>
#include <thread>

#include <fmt/format.h>

#include "cli/commands.hpp"
#include "cli/motion_files.hpp"
#include "common/errors.hpp"
#include "generate/generate.hpp"
#include "generate/osc_sender.hpp"
#include "motion/import.hpp"

namespace chor::cli {

namespace {

constexpr double kMaxRate = 1000;  // frames per second: far past any tracker, well inside a UDP socket

struct ReplayArgs {
  std::string input, osc, units = "cm", joint_map, as = "chor", body = "72057594037927936";
  std::vector<std::string> fps_in;
  double rate = 0;                 // 0: the recording's own
  std::optional<double> seconds;   // none: once through (or forever with --loop)
  int variation = 1;
  double faults = 0;               // the share of frames a bad network would spoil
  std::uint64_t seed = 1;
  bool loop = false, keep_height = false, quiet = false;
};

// A bad network between replay and its receiver (--faults P): of every frame,
// a share P/4 each is lost, sent twice, held back behind the next one, or has
// a few of its bytes overwritten; the rest go as they are. Seeded: the same
// faults every time.
class FaultyLink {
 public:
  FaultyLink(generate::OscSender& sender, double share, std::uint64_t seed) : sender_(sender), share_(share), rng_(seed) {}
  void send(std::vector<unsigned char> datagram) {
    const double r = std::uniform_real_distribution<double>(0, 1)(rng_);
    const int fault = r < share_ ? static_cast<int>(r / share_ * 4) : -1;
    if (fault == 1) sender_.send_datagram(datagram);  // twice
    if (fault == 3)
      for (int k = 0; k < 4; ++k) datagram[std::uniform_int_distribution<std::size_t>(0, datagram.size() - 1)(rng_)] ^= 0x5a;
    if (fault == 2) {  // held back: goes after the next frame
      if (held_.empty()) return void(held_ = std::move(datagram));
    }
    if (fault != 0) sender_.send_datagram(datagram);
    if (!held_.empty() && fault != 2) {
      sender_.send_datagram(held_);
      held_.clear();
    }
  }

 private:
  generate::OscSender& sender_;
  double share_;
  std::mt19937_64 rng_;
  std::vector<unsigned char> held_;
};

// The recording on Kinect25 at its own rate, stood on the floor as chor import stands it, the range taken.
Clip recording(const ReplayArgs& a) {
  const PrimeSpec spec = parse_prime(a.input, "FILE");
  ImportOptions options = generate::import_options({spec.file, spec.range, a.fps_in, a.units, a.joint_map, a.keep_height});
  options.fps = 0;  // its own rate: --rate paces it
  const Clip whole = import_clip(spec.file, options);
  const std::size_t end = spec.range.end.value_or(whole.frames());
  if (spec.range.begin >= end || end > whole.frames())
    throw ParameterError(fmt::format("{}: frames {}-{} are not within the file's {} frames (0-{})", spec.file.string(),
                                     spec.range.begin, end, whole.frames(), whole.frames()));
  return slice_frames(whole, spec.range.begin, end);
}

void check(const ReplayArgs& a) {
  if (!(a.rate >= 0) || a.rate > kMaxRate)
    throw ParameterError(fmt::format("--rate: {} is not between 0 (the recording's own) and {:g} fps", a.rate, kMaxRate));
  if (a.seconds && !(*a.seconds > 0 && *a.seconds <= 1e7))
    throw ParameterError(fmt::format("--seconds: {} is not above 0 (and at most 10,000,000)", *a.seconds));
  if (!(a.faults >= 0 && a.faults <= 1))
    throw ParameterError(fmt::format("--faults: {} is not a share from 0 to 1", a.faults));
  if (a.body.empty() || a.body.size() > 20 || a.body.find_first_not_of("0123456789") != std::string::npos)
    throw ParameterError(fmt::format("--body: '{}' is not a tracking ID (1 to 20 digits)", a.body));
  if (a.variation < 1 || a.variation > 999)
    throw ParameterError(fmt::format("--variation: {} is not from 1 to 999", a.variation));
}

void run_replay(const ReplayArgs& a) {
  check(a);
  generate::OscSender sender(a.osc, "--osc");  // a bad target is refused before the file is read
  const Clip clip = recording(a);
  const double fps = a.rate > 0 ? a.rate : clip.fps;
  // Frame i goes out i / fps after the first: the index and time run on through every loop.
  const long once = static_cast<long>(clip.frames());
  const long frames = a.seconds ? static_cast<long>(std::floor(*a.seconds * fps)) : (a.loop ? -1 : once);
  if (!a.quiet)
    fmt::print(stderr, "replay {} ({} frames at {:g} fps{}) to {} as {}, {}\n", clip.name, once, fps,
               a.rate > 0 ? fmt::format(", recorded at {:g}", clip.fps) : "", sender.target(),
               a.as == "kinectv2-osc" ? fmt::format("KinectV2-OSC's body {}", a.body) : fmt::format("/chor/v{}", a.variation),
               frames < 0 ? "looped until stopped" : fmt::format("{} frames", frames));
  FaultyLink faulty(sender, a.faults, a.seed);
  const auto start = std::chrono::steady_clock::now();
  for (long i = 0; frames < 0 || i < frames; ++i) {
    if (!a.loop && i == once) break;
    std::this_thread::sleep_until(start + std::chrono::duration<double>(static_cast<double>(i) / fps));
    const double t = static_cast<double>(i) / fps;
    const float* frame = clip.frame(static_cast<std::size_t>(i % once));
    if (a.as == "kinectv2-osc") {
      for (auto& datagram : generate::kinect_v2_osc_datagrams(a.body, clip.skeleton, frame))
        a.faults > 0 ? faulty.send(std::move(datagram)) : sender.send_datagram(datagram);
    } else if (a.faults > 0) {
      faulty.send(generate::frame_datagram(i, t, a.variation, clip.skeleton, frame));
    } else {
      sender.send_frame(i, t, a.variation, clip.skeleton, frame);
    }
  }
}

}  // namespace

void add_replay_command(CLI::App& app) {
  auto a = std::make_shared<ReplayArgs>();
  CLI::App* cmd = app.add_subcommand(
      "replay", "Play a recording over OSC in real time, as chor generate --stream --osc sends frames (a live rig's test source)");
  cmd->add_option("FILE", a->input,
                  "FILE[:START-END]: the recording (BVH, Kinect CSV or chor clip), put on Kinect25 as chor import "
                  "puts it, frames START to END-1 of the file")
      ->required();
  cmd->add_option("--osc", a->osc, "HOST:PORT to send to (/chor/vK/frame, /chor/vK/joint/NAME)")->required();
  cmd->add_option("--rate", a->rate, "Frames per second (0: the recording's own)")->capture_default_str();
  cmd->add_flag("--loop", a->loop, "Start again after the last frame, until stopped (or --seconds)");
  cmd->add_option("--seconds", a->seconds, "Stop after this many seconds (with --loop, or to play a part)");
  cmd->add_option("--variation", a->variation, "K in the addresses /chor/vK/...")->capture_default_str();
  cmd->add_option("--as", a->as,
                  "The layout sent: chor (a bundle a frame) or kinectv2-osc (the KinectV2-OSC bridge's: a message a "
                  "joint, /bodies/ID/joints/NAME x y z \"Tracked\"), for chor live --input")
      ->capture_default_str()
      ->check(CLI::IsMember({"chor", "kinectv2-osc"}));
  cmd->add_option("--body", a->body, "kinectv2-osc: the body's tracking ID in the addresses")->capture_default_str();
  cmd->add_option("--faults", a->faults,
                  "A bad network, for testing a receiver: this share of the frames is lost, duplicated, sent late "
                  "(after the next) or corrupted, a quarter each")
      ->capture_default_str();
  cmd->add_option("--seed", a->seed, "Seed of --faults: the same faults every time")->capture_default_str();
  cmd->add_option("--fps-in", a->fps_in, "The frame rate of a BVH or Kinect CSV file (N or PATTERN=N), as chor import");
  cmd->add_option("--units", a->units, "The BVH length unit: m, cm, mm, in or ft")->capture_default_str();
  cmd->add_option("--joint-map", a->joint_map, "JSON map onto Kinect25 for a BVH file, as chor import")
      ->check(CLI::ExistingFile);
  cmd->add_flag("--keep-height", a->keep_height, "The file's own heights (by default it stands on the floor, as chor import puts it)");
  cmd->add_flag("-q,--quiet", a->quiet, "No line on stderr");
  cmd->callback([a] { run_replay(*a); });
}

}  // namespace chor::cli
