// chor vocab: a vocabulary run's symbols; chor notate: a recording as a score of them (issue 32).
#include <filesystem>

#include <fmt/format.h>

#include "cli/commands.hpp"
#include "cli/motion_files.hpp"
#include "common/atomic_file.hpp"
#include "common/errors.hpp"
#include "generate/generate.hpp"
#include "generate/notation.hpp"
#include "model/model.hpp"
#include "model/vocabulary_file.hpp"

namespace chor::cli {

namespace fs = std::filesystem;

namespace {

// A vocabulary run, or a ParameterError saying which verb its kind takes.
model::Model vocabulary_run(const std::string& run) {
  model::Model m = model::load_run(run);
  if (!m.vocabulary)
    throw ParameterError(fmt::format("--model {}: is a {} model, not a movement vocabulary (chor train --vocabulary); "
                                     "chor generate dances it",
                                     run, m.partner ? "partner" : "solo"));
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
  const model::Model m = vocabulary_run(a.model);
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

}  // namespace

void add_vocab_command(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand("vocab", "Print a movement vocabulary's symbols (a run of chor train --vocabulary)");
  auto run = std::make_shared<std::string>();
  cmd->add_option("run", *run, "Vocabulary run folder")->required();
  cmd->callback([run] {
    vocabulary_run(*run);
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

}  // namespace chor::cli
