#include "eval/evaluate.hpp"

#include <cmath>
#include <ctime>

#include <fmt/format.h>

#include "common/errors.hpp"
#include "eval/methods.hpp"
#include "generate/generate.hpp"
#include "motion/corpus.hpp"
#include "train/windows.hpp"

namespace chor::eval {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::string corpus_file(const fs::path& corpus) {
  return (fs::is_directory(corpus) ? corpus / "corpus.json" : corpus).string();
}

// The model must read the corpus's frames: the same joints at the same rate.
void check_fits(const model::Model& model, const Corpus& corpus, const std::string& file) {
  if (!corpus.skeleton.same_joints(model.skeleton))
    throw InputError(
        file, 0, "skeleton",
        fmt::format("the corpus's {} joints ({}) are not those of the model {} ({} joints, {})", corpus.skeleton.size(),
                    corpus.skeleton_name, model.run.string(), model.skeleton.size(), model.skeleton_name));
  if (std::abs(corpus.fps - model.fps) > 1e-9)
    throw InputError(
        file, 0, "fps",
        fmt::format("the corpus is at {:g} fps, the model {} at {:g}", corpus.fps, model.run.string(), model.fps));
}

void check_splits(const Corpus& corpus, const std::string& file) {
  if (corpus.clip_count(Split::Validation) == 0)
    throw InputError(file, 0, "clips",
                     "has no validation clips: eval measures held-out dance (import with --val-fraction)");
  if (corpus.clip_count(Split::Train) == 0)
    throw InputError(file, 0, "clips", "has no training clips to hold generated dance to");
}

// Validation clips long enough for a prime, in corpus order (their indices).
std::vector<std::size_t> prime_sources(const Corpus& corpus, std::size_t frames) {
  std::vector<std::size_t> sources;
  for (std::size_t i = 0; i < corpus.clips.size(); ++i)
    if (corpus.clips[i].split == Split::Validation && corpus.clips[i].clip.frames() >= frames) sources.push_back(i);
  return sources;
}

Prime prime_at(const Corpus& corpus, std::size_t index, std::size_t begin, std::size_t frames) {
  return {corpus.clips[index].clip.name, index, begin, begin + frames};
}

// Deterministic: with clips enough, the first phrase of clips evenly spread
// over the validation clips; else the clips' phrases in turn (the first of
// each, then the second, ...).
std::vector<Prime> pick_primes(const Corpus& corpus, const Settings& s, std::size_t frames, const std::string& file) {
  const auto sources = prime_sources(corpus, frames);
  if (sources.empty())
    throw InputError(
        file, 0, "clips",
        fmt::format("no validation clip holds a prime of {} frames (--prime-seconds {:g})", frames, s.prime_seconds));
  const std::size_t wanted = static_cast<std::size_t>(s.primes);
  std::vector<Prime> primes;
  if (wanted <= sources.size()) {
    for (std::size_t i = 0; i < wanted; ++i)
      primes.push_back(prime_at(corpus, sources[i * sources.size() / wanted], 0, frames));
    return primes;
  }
  for (std::size_t round = 0; primes.size() < wanted; ++round) {
    const std::size_t before = primes.size();
    for (std::size_t i : sources)
      if ((round + 1) * frames <= corpus.clips[i].clip.frames() && primes.size() < wanted)
        primes.push_back(prime_at(corpus, i, round * frames, frames));
    if (primes.size() == before)
      throw ParameterError(fmt::format("--primes {}: the validation clips of {} hold only {} phrases of {} frames",
                                       s.primes, file, primes.size(), frames));
  }
  return primes;
}

}  // namespace

void Settings::validate() const {
  if (primes < 1 || primes > 1000) throw ParameterError(fmt::format("--primes: {} is not between 1 and 1000", primes));
  if (!(seconds > 0) || !std::isfinite(seconds) || seconds > 3600)
    throw ParameterError(fmt::format("--seconds: {} must be more than 0 and at most 3600", seconds));
  if (!(prime_seconds > 0) || !std::isfinite(prime_seconds) || prime_seconds > 600)
    throw ParameterError(fmt::format("--prime-seconds: {} must be more than 0 and at most 600", prime_seconds));
  if (generation.variations < 1 || generation.variations > 64)
    throw ParameterError(fmt::format("--variations: {} is not between 1 and 64", generation.variations));
  if (checkpoint != "best" && checkpoint != "latest")
    throw ParameterError(fmt::format("--checkpoint: '{}' is not best or latest", checkpoint));
  generation_settings(*this, 1, generation.seed).validate();  // the sampling controls, named as chor generate names them
}

QualityFigures quality_summary(const MotionFigures& m) {
  QualityFigures q;
  q.stretch_cm = m.stretch.mean_m * 100;
  q.speed_mps = m.energy.mean_mps;
  q.frozen_fraction = m.energy.frozen_fraction;
  q.frozen_s = m.energy.windows ? m.energy.frozen_fraction * static_cast<double>(m.energy.windows) * m.energy.window_s
                                : QualityFigures::kNaN;
  q.jerk_mps3 = m.jerk_mps3;
  q.skating_fraction = m.feet.fraction;
  if (m.novelty) q.novelty_m = m.novelty->mean_m;
  if (m.distribution) {
    q.fid_k = m.distribution->fid_k;
    q.fid_g = m.distribution->fid_g;
  }
  return q;
}

const Method* Report::find(const std::string& key) const {
  for (const Method& m : methods)
    if (m.key == key) return &m;
  return nullptr;
}

namespace {

Loaded load_inputs(const Inputs& in, const Settings& s) {
  Loaded l{model::load_run(in.model, s.checkpoint), std::nullopt, std::nullopt, {}, corpus_file(in.corpus)};
  l.corpus = load_corpus(in.corpus);
  check_fits(l.model, l.corpus, l.corpus_file);
  check_splits(l.corpus, l.corpus_file);
  if (in.baseline) {
    l.baseline = model::load_run(*in.baseline, s.checkpoint);
    check_fits(*l.baseline, l.corpus, l.corpus_file);
  }
  if (in.paper) {
    l.paper = model::load_run(*in.paper, s.checkpoint);
    check_fits(*l.paper, l.corpus, l.corpus_file);
  }
  return l;
}

MethodQuality quality_of(const Method& m) { return {m.key, m.label, quality_summary(m.motion), m.motion.minutes}; }

std::vector<TargetCheck> targets_of(const Report& r) {
  const Method* real = r.find("real");
  if (!real) return {};
  const MethodQuality model = quality_of(r.methods.front());
  std::optional<MethodQuality> mse, paper;
  if (const Method* b = r.find("mse_baseline")) mse = quality_of(*b);
  if (const Method* p = r.find("paper")) paper = quality_of(*p);
  return quality_targets(model, quality_summary(real->motion), mse ? &*mse : nullptr, paper ? &*paper : nullptr);
}

std::string today() {
  const std::time_t now = std::time(nullptr);
  std::tm local{};
  localtime_r(&now, &local);
  char text[16];
  std::strftime(text, sizeof text, "%Y-%m-%d", &local);
  return text;
}

}  // namespace

Report evaluate(const Inputs& in, const Settings& s, const std::function<void(const std::string&)>& progress) {
  s.validate();
  const Loaded l = load_inputs(in, s);
  Report r;
  r.model_run = in.model.string();
  r.checkpoint = l.model.checkpoint;  // the one read: latest where best fell back to it
  r.corpus = in.corpus.string();
  r.step = l.model.network.step;
  r.fps = l.model.fps;
  r.date = today();
  const std::size_t prime_frames = std::max(generate::kMinPrimeFrames, window_frames(r.fps, s.prime_seconds));
  const long frames = static_cast<long>(window_frames(r.fps, s.seconds));
  r.settings = s;
  r.settings.generation = generation_settings(s, frames, s.generation.seed);  // what prime 0 generated with
  r.primes = pick_primes(l.corpus, s, prime_frames, l.corpus_file);
  std::vector<Clip> primes;
  for (const Prime& p : r.primes) primes.push_back(slice_frames(l.corpus.clips[p.index].clip, p.begin, p.end));

  Measurer m(r, l.corpus, l.corpus_file, frames, progress);
  add_network(m, "model", network_label(l.model, "MDN model", "model (MSE head)"), l.model, l.corpus, primes, s,
              frames);
  add_comparisons(m, l, primes, s, frames, r.notes);
  m.add("constant_velocity", "constant velocity", "",
        validate_constant_velocity(l.model, l.corpus, *r.methods.front().validation),
        constant_velocity_from(primes, s, frames));
  m.add("real", "real held-out", "", std::nullopt, real_dance(l.corpus, frames), false);
  r.notes.push_back(
      "classifier: each method's 2-s windows against the real held-out ones (0.5 is chance); real held-out's "
      "column holds the training clips against them, the level of other real dance");
  r.notes.push_back("deterministic methods (MSE LSTM, constant velocity) give identical variations: diversity 0");
  r.notes.push_back(
      fmt::format("real held-out: the corpus's {} validation clip(s), each cut to {:g} s; its diversity "
                  "is between different clips (the level of unrelated dance)",
                  l.corpus.clip_count(Split::Validation), s.seconds));
  r.targets = targets_of(r);
  return r;
}

}  // namespace chor::eval
