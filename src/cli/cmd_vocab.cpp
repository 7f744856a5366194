// A movement vocabulary's verbs (issue 32): chor vocab, its symbols; chor notate, a recording as a score of
// them; chor compose, a score danced back.
#include <algorithm>
#include <filesystem>

#include <fmt/format.h>

#include "cli/commands.hpp"
#include "cli/motion_files.hpp"
#include "common/atomic_file.hpp"
#include "common/errors.hpp"
#include "generate/compose.hpp"
#include "generate/generate.hpp"
#include "generate/notation.hpp"
#include "model/model.hpp"
#include "model/vocabulary_file.hpp"

namespace chor::cli {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// A vocabulary run, or a ParameterError saying which verb its kind takes.
model::Model vocabulary_run(const std::string& run, const std::string& verb) {
  model::Model m = model::load_run(run);
  generate::require_vocabulary(m, verb);
  return m;
}

void print_vocabulary(const model::Vocabulary& v, const std::string& run) {
  fmt::print("vocabulary {}: {} symbols from {} training phrases of {} frames ({:.2f} s), codes of {} values\n", run,
             v.symbols.size(), v.phrases, v.phrase_frames, v.phrase_frames / v.fps, v.latent);
  fmt::print("  {:<6} {:>7} {:>9} {:>8}  prototype\n", "symbol", "phrases", "frequency", "spread");
  for (const model::Symbol& s : v.symbols)
    fmt::print("  {:<6} {:>7} {:>8.1f}% {:>8.3f}  {} at {:.2f} s\n", s.name, s.count,
               v.phrases > 0 ? 100.0 * static_cast<double>(s.count) / static_cast<double>(v.phrases) : 0.0, s.spread,
               s.prototype.clip, static_cast<double>(s.prototype.start) / v.fps);
}

struct NotateArgs {
  std::string model, recording, output;
  std::vector<std::string> fps_in;
  std::string units = "cm", joint_map;
  bool quiet = false;
};

void run_notate(const NotateArgs& a) {
  const model::Model m = vocabulary_run(a.model, "notate");
  const model::Vocabulary vocabulary = model::load_vocabulary(a.model);
  const PrimeSpec spec = parse_prime(a.recording, "RECORDING");
  const ImportOptions options = generate::import_options({{}, {}, a.fps_in, a.units, a.joint_map, false});
  const Clip recording = generate::read_prime(m, spec.file, spec.range, options);
  const generate::Score score = generate::notate(m, vocabulary, recording);
  if (!a.output.empty()) write_file_atomic(a.output, generate::to_json(score).dump(1) + "\n");
  if (a.quiet) return;
  fmt::print("{}: {} phrases of {} frames at {:g} fps\n", spec.file.string(), score.phrases.size(), score.phrase_frames,
             score.fps);
  fmt::print("{}", generate::score_text(score));
  if (!a.output.empty()) fmt::print("wrote {}\n", a.output);
}

struct ComposeArgs {
  std::string model, score, output, formats = "bvh,npy", prime;
  std::vector<std::string> fps_in;
  std::string units = "cm", joint_map, from = "codes";
  generate::ComposeOptions options;
  generate::Settings settings;
  bool quiet = false;
};

// The frame the dance starts from: --prime's last, or the first symbol's prototype's first.
Clip compose_start(const ComposeArgs& a, const model::Model& m, const model::Vocabulary& v, const generate::Score& s,
                   json& manifest) {
  if (a.prime.empty()) {
    manifest["start"] = {{"prototype", s.phrases.front().symbol}};
    return generate::composition_start(m, v, s);
  }
  const PrimeSpec spec = parse_prime(a.prime);
  const ImportOptions options = generate::import_options({{}, {}, a.fps_in, a.units, a.joint_map, false});
  manifest["start"] = {{"path", spec.file.string()},
                       {"range", {spec.range.begin, spec.range.end ? json(*spec.range.end) : json(nullptr)}}};
  return generate::read_prime(m, spec.file, spec.range, options);
}

void run_compose(ComposeArgs& a) {
  if (a.from != "codes" && a.from != "symbols")
    throw ParameterError(fmt::format("--from {}: must be codes (each phrase's own, where the score has one) or "
                                     "symbols (their centroids)", a.from));
  a.options.from_symbols = a.from == "symbols";
  const model::Model m = vocabulary_run(a.model, "compose");
  const auto formats = parse_formats(a.formats, m.skeleton, m.run.string());
  a.settings.validate();
  const model::Vocabulary vocabulary = model::load_vocabulary(a.model);
  const generate::Score score = generate::read_score(a.score);
  const std::string where = fs::is_regular_file(a.score) ? a.score : "score";
  const generate::ScoreCodes codes = generate::score_codes(score, vocabulary, a.options, where);
  json manifest = {{"format", "chor.composition"},
                   {"version", 1},
                   {"model", {{"run", m.run.string()}, {"checkpoint", m.checkpoint}, {"step", m.network.step}}},
                   {"fps", m.fps},
                   {"phrase_frames", codes.phrase_frames},
                   {"from", a.from},
                   {"join_seconds", a.options.join_seconds}};
  json symbols = json::array();
  for (const generate::ScorePhrase& p : score.phrases) symbols.push_back(p.symbol);
  manifest["score"] = {{"source", where == "score" ? a.score : where}, {"symbols", symbols}};
  const Clip start = compose_start(a, m, vocabulary, score, manifest);
  manifest.update(generate::to_json(a.settings));
  const std::vector<Clip> clips = generate::compose(m, codes, start, a.settings, "composition");
  manifest["variations"] = write_outputs(clips, formats, a.output);
  for (std::size_t k = 0; k < clips.size(); ++k)
    manifest["variations"][k]["sampler_seed"] = generate::variation_seed(a.settings.seed, static_cast<int>(k));
  write_file_atomic(fs::path(a.output) / "compose.json", manifest.dump(1) + "\n");
  if (a.quiet) return;
  const auto own = std::count_if(score.phrases.begin(), score.phrases.end(), [&](const generate::ScorePhrase& p) {
    return !p.z.empty() && !a.options.from_symbols;
  });
  fmt::print("composed {} phrases ({} frames, {:.1f} s at {:g} fps; {} from their own codes, {} from their symbols'), "
             "{} variation(s), into {}\n",
             codes.phrases(), clips.front().frames(), clips.front().seconds(), m.fps, own,
             static_cast<long>(codes.phrases()) - own, clips.size(), a.output);
  for (const Clip& c : clips) fmt::print("  {}\n", c.name);
}

}  // namespace

void add_vocab_command(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand("vocab", "Print a movement vocabulary's symbols (a run of chor train --vocabulary)");
  auto run = std::make_shared<std::string>();
  cmd->add_option("run", *run, "Vocabulary run folder")->required();
  cmd->callback([run] {
    vocabulary_run(*run, "vocab");
    print_vocabulary(model::load_vocabulary(*run), *run);
  });
}

void add_notate_command(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand("notate", "Notate a recording as a score of a movement vocabulary's symbols");
  auto a = std::make_shared<NotateArgs>();
  cmd->add_option("--model", a->model, "Vocabulary run folder (chor train --vocabulary)")->required();
  cmd->add_option("recording", a->recording, "BVH, Kinect CSV or chor clip, FILE or FILE:START-END (the file's frames)")
      ->required();
  cmd->add_option("-o,--output", a->output, "Score to write (JSON, chor.score)");
  cmd->add_option("--fps-in", a->fps_in, "The recording's true rate, as chor import's --fps-in: N or PATTERN=N");
  cmd->add_option("--units", a->units, "BVH length unit: cm, m, mm, in or ft")->capture_default_str();
  cmd->add_option("--joint-map", a->joint_map, "JSON map from the recording's joints to the model's");
  cmd->add_flag("-q,--quiet", a->quiet, "Print nothing");
  cmd->callback([a] { run_notate(*a); });
}

void add_compose_command(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand("compose", "Dance a score of a movement vocabulary's symbols");
  auto a = std::make_shared<ComposeArgs>();
  cmd->add_option("--model", a->model, "Vocabulary run folder (chor train --vocabulary)")->required();
  cmd->add_option("score", a->score, "A score: chor.score JSON (chor notate), a text file, or symbols as \"M12 M03\"")
      ->required();
  cmd->add_option("-o,--output", a->output, "Folder to write the composition and compose.json to")->required();
  cmd->add_option("--format", a->formats, "Comma-separated: bvh, csv (Kinect v2), npy")->capture_default_str();
  cmd->add_option("--from", a->from, "codes: each phrase's own code where the score has one; symbols: centroids")
      ->capture_default_str();
  cmd->add_option("--join", a->options.join_seconds, "Seconds over which codes are blended at each join")
      ->capture_default_str();
  cmd->add_option("--prime", a->prime, "Start from this phrase's last frame (FILE[:START-END]), not the prototype's");
  cmd->add_option("--fps-in", a->fps_in, "--prime's true rate, as chor import's --fps-in: N or PATTERN=N");
  cmd->add_option("--units", a->units, "--prime's BVH length unit: cm, m, mm, in or ft")->capture_default_str();
  cmd->add_option("--joint-map", a->joint_map, "JSON map from --prime's joints to the model's");
  add_settings_options(cmd, a->settings, {"Compositions to dance, each sampled on its own", "Seed of the sampling", ""});
  cmd->add_flag("-q,--quiet", a->quiet, "Print nothing");
  cmd->callback([a] { run_compose(*a); });
}

}  // namespace chor::cli
