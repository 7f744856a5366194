// chor session: a piece made in turns by an artist and a model, kept in a
// folder (session.json + parts/): new, continue, choose, add, list, export,
// replay. The work is generate/session.hpp's; this file parses and prints.
#include <charconv>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include "cli/commands.hpp"
#include "cli/motion_files.hpp"
#include "common/atomic_file.hpp"
#include "common/errors.hpp"
#include "generate/osc_sender.hpp"
#include "generate/session.hpp"
#include "motion/clip_store.hpp"

namespace chor::cli {

namespace fs = std::filesystem;
using nlohmann::json;
using generate::Part;
using generate::PartKind;
using generate::Session;

namespace {

// Exit status of a replay that does not reproduce (1 and 2 are bad input and parameters).
constexpr int kDoesNotReproduce = 5;

struct PhraseArgs {
  std::string phrase, units = "cm", joint_map;
  std::vector<std::string> fps_in;
  bool keep_height = false;
};

void add_phrase_options(CLI::App* cmd, PhraseArgs& a) {
  cmd->add_option("--phrase", a.phrase,
                  "FILE[:START-END]: the artist's phrase (BVH, Kinect CSV or chor clip), frames START to END-1 "
                  "of the file");
  cmd->add_option("--fps-in", a.fps_in, "A BVH or Kinect CSV phrase file's frame rate (N or PATTERN=N), as chor import; a chor "
                  "clip keeps its own");
  cmd->add_option("--units", a.units, "The phrase's BVH length unit: m, cm, mm, in or ft")->capture_default_str();
  cmd->add_option("--joint-map", a.joint_map, "JSON map onto Kinect25 for a BVH phrase, as chor import");
  cmd->add_flag("--keep-height", a.keep_height,
                "The phrase file's own heights (by default a BVH or Kinect CSV phrase stands on the floor, as chor "
                "import puts it)");
}

generate::PhraseSource phrase_source(const PhraseArgs& a) {
  if (a.phrase.empty()) throw ParameterError("--phrase: give the artist's phrase, FILE[:START-END]");
  const PrimeSpec spec = parse_prime(a.phrase, "--phrase");
  return {spec.file, spec.range, a.fps_in, a.units, a.joint_map, a.keep_height};
}

CLI::App* add_verb(CLI::App* session, const char* name, const char* what, std::string& dir) {
  CLI::App* cmd = session->add_subcommand(name, what);
  cmd->add_option("dir", dir, "The session folder")->required();
  return cmd;
}

std::string describe(const Part& p, double fps) {
  std::string line = fmt::format("{:<4} {:<6} {:>6} frames ({:.1f} s)  ", p.id,
                                 p.kind == PartKind::Human ? "artist" : "model", p.frames, p.frames / fps);
  if (p.kind == PartKind::Human) {
    const generate::FrameRange& r = p.phrase->range;
    return line + fmt::format("{} frames {}-{}", p.phrase->file.string(), r.begin,
                              r.end ? fmt::format("{}", *r.end) : "end");
  }
  const generate::GenerationRecord& g = *p.generation;
  line += fmt::format("variation {} of {}, seed {}, ", p.chosen, p.candidates.size(), g.settings.seed);
  if (!g.partner_start) return line + fmt::format("primed by {}", fmt::join(g.primed_by, " "));
  const bool facing = g.partner_start->from == "facing";
  return line + fmt::format("dancing with {}, starting {} ({} frames)", fmt::join(g.primed_by, " "),
                            facing ? "facing it" : "where " + g.partner_start->from + " left off",
                            g.partner_start->frames);
}

void print_next(const Session& s) {
  if (s.next_is_human())
    fmt::print("next: {}, the artist's: chor session add {} --phrase FILE[:START-END]\n", s.next_id(), s.dir.string());
  else if (s.mode == generate::SessionMode::Duet)
    fmt::print("next: {}, the model's partner for {}: chor session continue {} [--variations K]\n", s.next_id(),
               s.parts.back().id, s.dir.string());
  else
    fmt::print("next: {}, the model's: chor session continue {} --frames N [--variations K]\n", s.next_id(),
               s.dir.string());
}

void print_session(const Session& s) {
  fmt::print("session {} ({}; model {}, {} checkpoint; {:g} fps)\n", s.dir.string(), to_string(s.mode), s.run,
             s.checkpoint, s.fps);
  for (const Part& p : s.parts) fmt::print("  {}\n", describe(p, s.fps));
  print_next(s);
}

// ------------------------------------------------------------------ verbs

struct NewArgs {
  std::string dir, model, checkpoint = "best", mode;
  PhraseArgs phrase;
};

void run_new(const NewArgs& a) {
  if (a.model.empty()) throw ParameterError("--model: give the run folder (from chor train)");
  const generate::SessionMode mode = generate::parse_session_mode(a.mode);
  const generate::PhraseSource first = phrase_source(a.phrase);
  const model::Model model = model::load_run(a.model, a.checkpoint);
  print_session(generate::create_session(a.dir, model, mode, first));
}

struct ContinueArgs {
  std::string dir, osc;
  generate::Settings settings;
  bool frames_given = false;
};

// The new part's variations over OSC, played at the session's rate once they are saved.
void play_part(generate::OscSender& osc, const Session& s, const Part& p) {
  std::vector<Clip> clips;
  for (const generate::Candidate& c : p.candidates) clips.push_back(load_clip(s.dir / c.clip));
  fmt::print(stderr, "playing {} ({} variation(s), {:.1f} s) over OSC to {}\n", p.id, clips.size(), p.frames / s.fps,
             osc.target());
  generate::play_over_osc(osc, clips, s.fps);
}

void run_continue(const ContinueArgs& a) {
  a.settings.validate();  // a refusal should not wait for the model
  std::unique_ptr<generate::OscSender> osc;
  if (!a.osc.empty()) osc = std::make_unique<generate::OscSender>(a.osc, "--osc");
  Session s = generate::load_session(a.dir);
  if (a.frames_given && s.mode == generate::SessionMode::Duet)
    throw ParameterError("--frames: a duet's partner dances as long as its leader (the artist's phrase); leave it out");
  const model::Model model = generate::load_session_model(s);
  generate::continue_model(s, model, a.settings);
  const Part& p = s.parts.back();
  fmt::print("{}: {} variation(s) x {} frames ({:.1f} s), variation 1 chosen\n", p.id, p.candidates.size(), p.frames,
             p.frames / s.fps);
  for (const generate::Candidate& c : p.candidates) fmt::print("  {}\n", (s.dir / c.clip).string());
  if (p.candidates.size() > 1)
    fmt::print("another: chor session choose {} {} K (1 to {})\n", s.dir.string(), p.id, p.candidates.size());
  print_next(s);
  if (osc) play_part(*osc, s, p);
}

struct ChooseArgs {
  std::string dir, part, variation;
};

void run_choose(const ChooseArgs& a) {
  int k = 0;
  const char* end = a.variation.data() + a.variation.size();
  if (auto [ptr, ec] = std::from_chars(a.variation.data(), end, k); ec != std::errc() || ptr != end)
    throw ParameterError(fmt::format("choose: '{}' is not a variation number", a.variation));
  Session s = generate::load_session(a.dir);
  generate::choose(s, a.part, k);
  fmt::print("{}: variation {} ({})\n", a.part, k, s.dir.string());
}

struct AddArgs {
  std::string dir;
  PhraseArgs phrase;
};

void run_add(const AddArgs& a) {
  const generate::PhraseSource phrase = phrase_source(a.phrase);
  Session s = generate::load_session(a.dir);
  const model::Model model = generate::load_session_model(s);
  generate::add_human(s, model, phrase);
  fmt::print("{}\n", describe(s.parts.back(), s.fps));
  print_next(s);
}

struct ListArgs {
  std::string dir;
  bool json = false;
};

void run_list(const ListArgs& a) {
  const Session s = generate::load_session(a.dir);
  if (a.json) return fmt::print("{}\n", generate::session_to_json(s).dump(1));
  print_session(s);
}

struct ExportArgs {
  std::string dir, output, formats = "bvh,npy";
};

// The clips in each format (a duet's couple as a chor clip besides: BVH and
// Kinect CSV hold one body), then export.json (last: it names only complete files).
void run_export(const ExportArgs& a) {
  if (a.output.empty()) throw ParameterError("-o/--output: give a folder to export to");
  const Session s = generate::load_session(a.dir);
  const auto formats = parse_formats(a.formats, s.parts.front().chosen_clip.skeleton, s.dir.string());
  std::vector<generate::ExportedClip> exported = generate::export_piece(s);
  std::vector<Clip> clips;
  for (const auto& e : exported) clips.push_back(e.clip);
  json outputs = write_outputs(clips, formats, a.output);
  if (s.mode == generate::SessionMode::Duet)
    if (std::optional<generate::ExportedClip> couple = generate::export_couple(s, exported)) {
      outputs.push_back(write_outputs({couple->clip}, {"npy"}, a.output).at(0));
      exported.push_back(std::move(*couple));
    }
  for (std::size_t i = 0; i < exported.size(); ++i) {
    json parts = json::array();
    for (const auto& seg : exported[i].segments) parts.push_back({{"id", seg.id}, {"frames", {seg.begin, seg.end}}});
    outputs[i]["frames"] = exported[i].clip.frames();
    outputs[i]["parts"] = parts;
  }
  const json manifest = {{"format", "chor.session-export"}, {"version", 1},
                         {"session", fs::absolute(s.dir).lexically_normal().string()},
                         {"mode", to_string(s.mode)},        {"fps", s.fps},
                         {"outputs", outputs}};
  write_file_atomic(fs::path(a.output) / "export.json", manifest.dump(1) + "\n");
  for (const auto& e : exported) {
    std::vector<std::string> ids;
    for (const auto& seg : e.segments) ids.push_back(seg.id);
    fmt::print("wrote {} ({} frames, {:.1f} s: {}) to {}\n", e.clip.name, e.clip.frames(), e.clip.seconds(),
               fmt::join(ids, " "), a.output);
  }
}

void run_replay(const std::string& dir) {
  const Session s = generate::load_session(dir);
  const model::Model model = generate::load_session_model(s);
  const std::vector<generate::ReplayResult> results = generate::replay_session(s, model);
  std::vector<std::string> differing;
  for (const auto& r : results) {
    static const char* status[] = {"matches", "DIFFERS", "unchecked"};
    fmt::print("  {:<4} {:<9} {}\n", r.id, status[r.status], r.detail);
    if (r.status == generate::ReplayResult::Differs) differing.push_back(r.id);
  }
  if (!differing.empty()) {
    fmt::print(stderr, "chor: session {} does not reproduce: {}\n", dir, fmt::join(differing, " "));
    throw CLI::RuntimeError(kDoesNotReproduce);
  }
  fmt::print("session {} reproduces ({} parts)\n", dir, results.size());
}

}  // namespace

void add_session_command(CLI::App& app) {
  CLI::App* session =
      app.add_subcommand("session", "Make a piece in turns with the model: the artist's phrases and its continuations");
  session->require_subcommand(1);

  auto n = std::make_shared<NewArgs>();
  CLI::App* cmd = add_verb(session, "new", "Start a session from the artist's first phrase A1", n->dir);
  cmd->add_option("--model", n->model, "Run folder (from chor train)");
  cmd->add_option("--checkpoint", n->checkpoint, "best (lowest validation NLL) or latest")->capture_default_str();
  cmd->add_option("--mode", n->mode,
                  "alternating (the piece A1 B1 A2 B2 ...; each B continues it all), reinterpretation (the artist "
                  "reinterprets each B; each B continues the latest A) or duet (a partner model: each B dances with "
                  "its A, over the same frames)");
  add_phrase_options(cmd, n->phrase);
  cmd->callback([n] { run_new(*n); });

  auto c = std::make_shared<ContinueArgs>();
  generate::Settings& s = c->settings;
  cmd = add_verb(session, "continue", "The model's next part B, in one or more variations", c->dir);
  cmd->add_option("--frames", s.frames, "Frames to generate (not in a duet: B is as long as its A)")
      ->capture_default_str();
  add_settings_options(cmd, s, {"Variations to choose from", "Seed of the sampling", "In a duet (a partner model)"});
  cmd->add_option("--osc", c->osc,
                  "Then play the part's variations as OSC over UDP to HOST:PORT, at the session's rate "
                  "(/chor/vK/frame, /chor/vK/joint/NAME)");
  cmd->callback([c, cmd] {
    c->frames_given = cmd->count("--frames") > 0;
    run_continue(*c);
  });

  auto ch = std::make_shared<ChooseArgs>();
  cmd = add_verb(session, "choose", "Put variation K of a model part in the piece", ch->dir);
  cmd->add_option("part", ch->part, "The part: B1, B2, ...")->required();
  cmd->add_option("variation", ch->variation, "K, from 1")->required();
  cmd->callback([ch] { run_choose(*ch); });

  auto ad = std::make_shared<AddArgs>();
  cmd = add_verb(session, "add", "Add the artist's next phrase A", ad->dir);
  add_phrase_options(cmd, ad->phrase);
  cmd->callback([ad] { run_add(*ad); });

  auto l = std::make_shared<ListArgs>();
  cmd = add_verb(session, "list", "The parts so far and what comes next", l->dir);
  cmd->add_flag("--json", l->json, "Print session.json's content");
  cmd->callback([l] { run_list(*l); });

  auto e = std::make_shared<ExportArgs>();
  cmd = add_verb(session, "export",
                 "Write the piece (alternating), the artist's and the model's parts (reinterpretation), or the "
                 "leader and the partner, apart and as one couple clip (duet)",
                 e->dir);
  cmd->add_option("-o,--output", e->output, "Folder to write to");
  cmd->add_option("--format", e->formats, "Comma-separated: bvh, csv (kinect25), npy")->capture_default_str();
  cmd->callback([e] { run_export(*e); });

  auto r = std::make_shared<std::string>();
  cmd = add_verb(session, "replay", "Regenerate every model part from its provenance and compare the bytes", *r);
  cmd->callback([r] { run_replay(*r); });
}

}  // namespace chor::cli
