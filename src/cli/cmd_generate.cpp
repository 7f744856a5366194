// chor generate: a trained run + a priming phrase -> K continuations as BVH,
// Kinect v2 CSV and numpy clips, or a live stream of JSON lines.
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <iterator>
#include <memory>
#include <set>
#include <thread>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cli/commands.hpp"
#include "cli/motion_files.hpp"
#include "common/atomic_file.hpp"
#include "common/errors.hpp"
#include "generate/generate.hpp"
#include "generate/osc_sender.hpp"
#include "generate/partner.hpp"
#include "motion/clip_store.hpp"
#include "motion/couple_clip.hpp"
#include "motion/floor.hpp"

namespace chor::cli {

namespace fs = std::filesystem;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

namespace {

constexpr const char* kDefaultFormats = "bvh,npy";

struct GenerateArgs {
  std::string model, checkpoint = "best", prime, output, formats = kDefaultFormats;
  std::string partner_of, partner_start;  // a partner model's leader, and the follower's first frames
  std::string prime_partner;              // a model of both dancers: dancer B's recording beside --prime's A
  std::vector<std::string> fps_in;
  std::string units = "cm", joint_map, osc;
  generate::Settings settings;
  bool stream = false, quiet = false, keep_height = false;
  double rate = 30;
};

ImportOptions prime_options(const GenerateArgs& a) {
  return generate::import_options({{}, {}, a.fps_in, a.units, a.joint_map, a.keep_height});
}

// generate.json but its variations: the settings (settings.hpp's one JSON
// form; "variations" is then replaced by the list of clips written, one per variation).
json provenance(const GenerateArgs& a, const model::Model& model, const PrimeSpec& spec, const Clip& prime) {
  json j = {{"format", "chor.generation"},
            {"version", 1},
            {"model", {{"run", model.run.string()}, {"checkpoint", model.checkpoint}, {"step", model.network.step}}},
            {"prime",
             {{"path", spec.file.string()},
              {"range", {spec.range.begin, spec.range.end ? json(*spec.range.end) : json(nullptr)}},
              {"frames", prime.frames()}}},
            {"fps", model.fps},
            {"precision", generate::precision_used(model, a.settings.bf16)}};
  j.update(generate::to_json(a.settings));
  return j;
}

void print_model(const model::Model& m) {
  const nn::ModelConfig& c = m.network.layout.config;
  fmt::print(stderr, "model  {} ({} checkpoint, step {}): {}x{} LSTM + {} (m {}), {} target, {} at {:g} fps\n",
             m.run.string(), m.checkpoint, m.network.step, c.layers, c.hidden,
             c.head == nn::HeadKind::Mdn ? "MDN" : "MSE", c.mixtures, c.delta ? "delta" : "absolute",
             m.skeleton_name, m.fps);
}

// One frame of every variation as JSON lines (and OSC bundles); false when stdout is gone.
bool emit_frame(long t, const model::Model& model, const std::vector<float>& frames, int streams,
                generate::OscSender* osc, fmt::memory_buffer& line) {
  const std::size_t joints = model.skeleton.size();
  for (int k = 0; k < streams; ++k) {
    line.clear();
    fmt::format_to(std::back_inserter(line), "{{\"frame\":{},\"variation\":{},\"t\":{:.4f},\"positions\":[", t,
                   k + 1, static_cast<double>(t) / model.fps);
    const float* p = frames.data() + static_cast<std::size_t>(k) * joints * 3;
    for (std::size_t j = 0; j < joints; ++j)
      fmt::format_to(std::back_inserter(line), "{}[{:.5f},{:.5f},{:.5f}]", j ? "," : "", p[j * 3], p[j * 3 + 1],
                     p[j * 3 + 2]);
    line.append(std::string_view("]}\n"));
    if (osc) osc->send_frame(t, static_cast<double>(t) / model.fps, k + 1, model.skeleton, p);
    if (std::fwrite(line.data(), 1, line.size(), stdout) != line.size()) return false;
  }
  return std::fflush(stdout) == 0;
}

// One JSON object per line: a header, then every frame of every variation;
// with --osc, each frame also goes out as OSC bundles (osc_sender.hpp). A
// partner's stream starts with its start's frames, so that frame t is the
// leader's frame t, and ends at the leader's last.
void stream_frames(const GenerateArgs& a, const model::Model& model, const Clip& prime,
                   generate::OscSender* osc, const Clip* leader = nullptr) {
  if (a.settings.frames < 0) throw ParameterError("--frames: must be 0 (stream until stopped) or more");
  if (!(a.rate >= 0)) throw ParameterError("--rate: frames per second must be 0 (as fast as possible) or more");
  generate::Settings checked = a.settings;
  checked.frames = 1;  // a stream may be endless; the other settings are checked as for files
  checked.validate();
  std::signal(SIGPIPE, SIG_IGN);  // a reader that goes away ends the stream, not the process
  generate::Generator generator(model, prime, a.settings, leader);  // its frames come out at the prime's height
  json header = {{"format", "chor.stream"},       {"version", 1},
                 {"fps", model.fps},              {"rate", a.rate},
                 {"variations", generator.streams()}, {"units", "m"},
                 {"up", "y"},                     {"skeleton", skeleton_to_json(model.skeleton)}};
  if (std::fputs((header.dump() + "\n").c_str(), stdout) < 0 || std::fflush(stdout) != 0) return;
  fmt::memory_buffer line;
  const auto start = Clock::now();
  const long first = leader ? static_cast<long>(prime.frames()) : 0;
  const auto pace = [&](long t) {
    if (a.rate > 0) std::this_thread::sleep_until(start + std::chrono::duration<double>(t / a.rate));
  };
  std::vector<float> shown(prime.positions.size() / prime.frames() * generator.streams());
  for (long t = 0; t < first; ++t) {
    pace(t);
    for (int k = 0; k < generator.streams(); ++k)
      std::copy_n(prime.frame(t), prime.joints() * 3, shown.data() + k * prime.joints() * 3);
    if (!emit_frame(t, model, shown, generator.streams(), osc, line)) return;
  }
  for (long t = first; a.settings.frames == 0 || t < first + a.settings.frames; ++t) {
    if (leader && generator.frames_left() == 0) return;
    pace(t);
    shown = generator.next();
    if (!emit_frame(t, model, shown, generator.streams(), osc, line)) return;
  }
}

// The partner's first frames: --partner-start's recording, or the leader's first second turned to face it.
Clip partner_start(const GenerateArgs& a, const model::Model& model, const Clip& leader, const ImportOptions& options) {
  if (a.partner_start.empty())
    return generate::facing_start(leader, static_cast<std::size_t>(generate::kPartnerStartSeconds * model.fps));
  const PrimeSpec spec = parse_prime(a.partner_start, "--partner-start");
  Clip start = generate::read_prime(model, spec.file, spec.range, options);
  if (start.frames() >= leader.frames())
    throw ParameterError(fmt::format("--partner-start: its {} frames are not shorter than the leader's {}",
                                     start.frames(), leader.frames()));
  return start;
}

// A partner model: the leader read as a prime is (so an unmappable skeleton
// gets chor import's error), then K partners for its whole length.
void run_partner(const GenerateArgs& a, const model::Model& model, generate::OscSender* osc) {
  const PrimeSpec spec = parse_prime(a.partner_of, "--partner-of");
  std::set<std::string> formats;
  if (!a.stream) {
    if (a.output.empty()) throw ParameterError("-o/--output: give a folder to write to (or --stream)");
    formats = parse_formats(a.formats, model.skeleton, model.run.string());
  }
  // A leader and --partner-start's recording are a couple: read at their files'
  // heights, then stood on one floor (floor.hpp), unless --keep-height.
  ImportOptions options = prime_options(a);
  const bool one_floor = !a.partner_start.empty() && !a.keep_height &&
                         !(is_chor_clip_file(spec.file) && is_chor_clip_file(parse_prime(a.partner_start).file));
  options.keep_height = options.keep_height || one_floor;
  Clip leader = generate::read_prime(model, spec.file, spec.range, options);
  Clip start = partner_start(a, model, leader, options);
  if (one_floor) stand_on_floor({&leader, &start});
  if (!a.quiet) {
    print_model(model);
    fmt::print(stderr, "leader {} frames {}-{} -> {} frames at {:g} fps; the partner starts {}\n",
               spec.file.string(), spec.range.begin, spec.range.end ? fmt::format("{}", *spec.range.end) : "end",
               leader.frames(), model.fps,
               a.partner_start.empty() ? "facing it 1 m away" : fmt::format("as {}", a.partner_start));
  }
  if (a.stream) return stream_frames(a, model, start, osc, &leader);
  const std::vector<Clip> clips = generate::partners(model, leader, start, a.settings);
  json manifest = provenance(a, model, spec, leader);
  manifest["kind"] = "partner";
  manifest["reach_m"] = generate::partner_reach(model, a.settings);
  manifest["frames"] = leader.frames();
  manifest["leader"] = manifest["prime"];
  manifest["prime"] = {{"path", a.partner_start.empty() ? json(nullptr) : json(a.partner_start)},
                       {"frames", start.frames()}};
  manifest["variations"] = write_outputs(clips, formats, a.output);
  for (std::size_t k = 0; k < clips.size(); ++k)
    manifest["variations"][k]["sampler_seed"] = generate::variation_seed(a.settings.seed, static_cast<int>(k));
  write_file_atomic(fs::path(a.output) / "generate.json", manifest.dump(1) + "\n");
  fmt::print("wrote {} partner(s) x {} frames ({:.1f} s at {:g} fps) to {}\n", clips.size(), leader.frames(),
             static_cast<double>(leader.frames()) / model.fps, model.fps, a.output);
  for (const Clip& c : clips) fmt::print("  {}\n", c.name);
}

// --prime continues a phrase with a solo model; --partner-of dances with a leader with a partner model.
void check_kind(const GenerateArgs& a, const model::Model& model) {
  if (a.prime.empty() == a.partner_of.empty())
    throw ParameterError("give --prime FILE (a phrase a solo model continues) or --partner-of FILE (a leader a "
                         "partner model dances with), one of them");
  if (model.partner && !a.prime.empty())
    throw ParameterError(fmt::format("--prime: {} is a partner model: it dances with a leader, give --partner-of FILE",
                                     model.run.string()));
  if (!model.partner && !a.partner_of.empty())
    throw ParameterError(fmt::format("--partner-of: {} is a solo model: it continues a phrase, give --prime FILE (a "
                                     "partner model is trained with chor train --partner)",
                                     model.run.string()));
  if (!a.partner_start.empty() && a.partner_of.empty())
    throw ParameterError("--partner-start: the follower's first frames, beside --partner-of");
  if (!a.prime_partner.empty() && a.prime.empty())
    throw ParameterError("--prime-partner: the second dancer of --prime's couple, beside --prime");
}

// A model of both dancers writes chor clips (npy): a BVH or Kinect CSV file holds one body.
std::string output_formats(const GenerateArgs& a, const model::Model& model) {
  return a.formats == kDefaultFormats && is_couple(model.skeleton) ? "npy" : a.formats;
}

void run_generate(const GenerateArgs& a) {
  if (!a.osc.empty() && !a.stream) throw ParameterError("--osc: sends a stream: give --stream too");
  // Checked (and resolved) first: a mistyped target should not wait for the model.
  std::unique_ptr<generate::OscSender> osc;
  if (!a.osc.empty()) osc = std::make_unique<generate::OscSender>(a.osc, "--osc");
  const model::Model model = model::load_run(a.model, a.checkpoint);
  check_kind(a, model);
  if (model.partner) return run_partner(a, model, osc.get());
  const PrimeSpec spec = parse_prime(a.prime);
  std::set<std::string> formats;
  if (!a.stream) {  // the parameters first: a refusal should not wait for the prime
    if (a.output.empty()) throw ParameterError("-o/--output: give a folder to write to (or --stream)");
    formats = parse_formats(output_formats(a, model), model.skeleton, model.run.string());
    a.settings.validate();
  }
  const ImportOptions options = prime_options(a);
  const Clip prime = a.prime_partner.empty()
                         ? generate::read_prime(model, spec.file, spec.range, options)
                         : generate::read_couple_prime(model, {spec.file, a.prime_partner}, spec.range, options);
  if (!a.quiet) {
    print_model(model);
    fmt::print(stderr, "prime  {} frames {}-{} -> {} frames at {:g} fps\n", spec.file.string(), spec.range.begin,
               spec.range.end ? fmt::format("{}", *spec.range.end) : "end", prime.frames(), model.fps);
    if (model.coords == Coordinates::Rotations && (a.settings.hold_bones || a.settings.rigid))
      fmt::print(stderr, "note: --hold-bones and --rigid change nothing for a model in rotation coordinates: its "
                         "frames are on the prime's body already\n");
  }
  if (a.stream) return stream_frames(a, model, prime, osc.get());
  const auto t0 = Clock::now();
  const std::vector<Clip> clips = generate::continuations(model, prime, a.settings);
  const double seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  json manifest = provenance(a, model, spec, prime);
  if (!a.prime_partner.empty()) manifest["prime"]["partner"] = a.prime_partner;
  // Every variation in each format, then generate.json (written last: a folder
  // whose generate.json names a file holds that file complete).
  manifest["variations"] = write_outputs(clips, formats, a.output);
  for (std::size_t k = 0; k < clips.size(); ++k)
    manifest["variations"][k]["sampler_seed"] = generate::variation_seed(a.settings.seed, static_cast<int>(k));
  write_file_atomic(fs::path(a.output) / "generate.json", manifest.dump(1) + "\n");
  const double frames = static_cast<double>(a.settings.frames) * a.settings.variations;
  fmt::print("wrote {} variation(s) x {} frames ({:.1f} s at {:g} fps) to {}\n", clips.size(), a.settings.frames,
             static_cast<double>(a.settings.frames) / model.fps, model.fps, a.output);
  for (const Clip& c : clips) fmt::print("  {}\n", c.name);
  fmt::print("generation: {:.0f} frames/s ({:.0f}x real time per variation)\n", frames / seconds,
             static_cast<double>(a.settings.frames) / seconds / model.fps);
}

}  // namespace

void add_generate_command(CLI::App& app) {
  auto a = std::make_shared<GenerateArgs>();
  generate::Settings& s = a->settings;
  CLI::App* cmd = app.add_subcommand("generate", "Continue a movement phrase with a trained model, or dance a partner for a leader (BVH, CSV, numpy, or a stream)");
  cmd->add_option("--model", a->model, "Run folder (from chor train)")->required();
  cmd->add_option("--checkpoint", a->checkpoint, "best (lowest validation NLL) or latest")
      ->capture_default_str()
      ->check(CLI::IsMember({"best", "latest"}));
  cmd->add_option("--prime", a->prime,
                  "FILE[:START-END]: the phrase to continue (BVH, Kinect CSV or chor clip), frames START to END-1 "
                  "of the file");
  cmd->add_option("--prime-partner", a->prime_partner,
                  "FILE: with a model of both dancers (chor train on a couple corpus, without --partner), dancer B's "
                  "recording of --prime's couple (A's), aligned as chor import --couples does; the model continues "
                  "both")
      ->check(CLI::ExistingFile);
  cmd->add_option("--partner-of", a->partner_of,
                  "FILE[:START-END]: with a partner model (chor train --partner), the leader to dance with: the "
                  "partner is generated for the whole recording or the range, in its world frame");
  cmd->add_option("--partner-start", a->partner_start,
                  "FILE[:START-END]: with --partner-of, the partner's first frames (a recording in the leader's world "
                  "frame, from the leader's first frame on); default: the leader's first second turned to face it "
                  "1 m away");
  cmd->add_option("--frames", s.frames, "Frames to generate (with --stream, 0: until stopped)")->capture_default_str();
  add_settings_options(cmd, s,
                       {"Continuations to generate (partners, with a partner model)",
                        "Seed of the sampling: the same seed gives the same dance", "With a partner model"});
  cmd->add_flag("--include-prime", s.include_prime, "Start each output with the prime");
  cmd->add_option("-o,--output", a->output, "Folder to write the variations and generate.json to");
  cmd->add_option("--format", a->formats, "Comma-separated: bvh, csv (Kinect v2, kinect25 models), npy")
      ->capture_default_str();
  cmd->add_flag("--stream", a->stream, "Print frames as JSON lines on stdout instead of writing files");
  cmd->add_option("--rate", a->rate, "With --stream: frames per second (0: as fast as possible)")->capture_default_str();
  cmd->add_option("--osc", a->osc,
                  "With --stream: also send every frame as OSC over UDP to HOST:PORT (/chor/vK/frame, "
                  "/chor/vK/joint/NAME)");
  cmd->add_option("--fps-in", a->fps_in,
                  "The frame rate of a BVH or Kinect CSV prime, leader or partner file (N or PATTERN=N), as chor "
                  "import; a chor clip keeps its own");
  cmd->add_option("--units", a->units, "The prime's BVH length unit: m, cm, mm, in or ft")->capture_default_str();
  cmd->add_option("--joint-map", a->joint_map, "JSON map onto Kinect25 for a BVH prime, as chor import")
      ->check(CLI::ExistingFile);
  cmd->add_flag("--keep-height", a->keep_height,
                "The prime's (leader's, partner's) own heights: by default a BVH or Kinect CSV file stands on the "
                "floor, as chor import puts it. The model dances on the floor either way; its frames are moved to "
                "the prime's height");
  cmd->add_flag("-q,--quiet", a->quiet, "No model and prime lines on stderr");
  cmd->callback([a] { run_generate(*a); });
}

}  // namespace chor::cli
