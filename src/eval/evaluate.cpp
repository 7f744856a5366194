#include "eval/evaluate.hpp"

#include <cmath>
#include <ctime>

#include <fmt/format.h>

#include "common/errors.hpp"
#include "generate/generate.hpp"
#include "motion/corpus.hpp"
#include "train/train_config.hpp"
#include "train/validation.hpp"
#include "train/windows.hpp"

namespace chor::eval {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// Every method's clips (primes x variations), grouped by prime for diversity.
struct Generated {
  std::vector<Clip> clips;
  std::vector<ClipSet> by_prime() const;
  std::size_t variations = 1;
};

std::vector<ClipSet> Generated::by_prime() const {
  std::vector<ClipSet> groups;
  for (std::size_t first = 0; first < clips.size(); first += variations) {
    ClipSet g;
    for (std::size_t k = first; k < std::min(clips.size(), first + variations); ++k) g.clips.push_back(&clips[k]);
    groups.push_back(std::move(g));
  }
  return groups;
}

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

// The validation clips in the network's coordinates and with its own
// normalization: a corpus other than the one it was trained on is read the
// way the network reads.
train::ModelFrames held_out(const Corpus& corpus, const model::Model& m) {
  const FrameCodec codec(m.coords, m.skeleton, (m.run / "config.json").string());
  train::ModelFrames frames;
  frames.dims = codec.width();
  frames.normalization = m.normalization;
  for (const CorpusClip& c : corpus.clips)
    if (c.split == Split::Validation) frames.entries.push_back(train::model_entry(c, codec));
  return frames;
}

train::TrainConfig training_of(const model::Model& m) {
  const std::string file = (m.run / "config.json").string();
  return train::train_config_from_json(m.network.config.at("train"), file);
}

Validation validate_network(const model::Model& m, const Corpus& corpus) {
  const train::TrainConfig t = training_of(m);
  const train::ValidationMetrics v = train::validation_metrics(
      m.network.layout, m.network.params, held_out(corpus, m), t.seq, t.val_windows, t.batch);
  Validation r;
  r.nll_per_frame = v.nll;
  r.nll_per_dim = v.nll / static_cast<double>(m.network.layout.config.input);
  r.mse = v.mse;
  r.windows = v.windows;
  r.window_frames = t.seq + 1;
  return r;
}

// Eq. (7) on the validation windows the model was measured on.
Validation validate_constant_velocity(const model::Model& m, const Corpus& corpus, const Validation& model) {
  const train::TrainConfig t = training_of(m);
  Validation r;
  r.mse = train::constant_velocity_mse(held_out(corpus, m), t.seq, t.val_windows);
  r.windows = model.windows;
  r.window_frames = model.window_frames;
  return r;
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

generate::Settings generation_settings(const Settings& s, long frames, std::uint64_t seed) {
  return {.frames = frames, .variations = s.variations, .seed = seed, .sampling = s.sampling,
          .hold_bones = s.hold_bones, .rigid = s.rigid, .plant_feet = s.plant_feet};
}

Generated generate_from(const model::Model& model, const std::vector<Clip>& primes, const Settings& s, long frames) {
  Generated g;
  g.variations = static_cast<std::size_t>(s.variations);
  for (std::size_t i = 0; i < primes.size(); ++i) {
    // Prime i samples with seed S + i: unrelated draws for each prime, all from one --seed.
    auto clips =
        generate::continuations(model, primes[i], generation_settings(s, frames, s.seed + i));
    for (Clip& c : clips) g.clips.push_back(std::move(c));
  }
  return g;
}

Generated constant_velocity_from(const std::vector<Clip>& primes, const Settings& s, long frames) {
  Generated g;
  g.variations = static_cast<std::size_t>(s.variations);
  for (const Clip& p : primes) {
    const Clip c = constant_velocity_continuation(p, static_cast<std::size_t>(frames));
    for (int k = 0; k < s.variations; ++k) g.clips.push_back(c);  // deterministic: K identical variations
  }
  return g;
}

// The held-out clips, each cut to the generated length: real dance measured as the generated is.
Generated real_dance(const Corpus& corpus, long frames) {
  Generated g;
  for (const CorpusClip& c : corpus.clips)
    if (c.split == Split::Validation)
      g.clips.push_back(slice_frames(c.clip, 0, std::min(c.clip.frames(), static_cast<std::size_t>(frames))));
  g.variations = std::max<std::size_t>(1, g.clips.size());  // one group: how far unrelated real dance lies apart
  return g;
}

std::string pair_name(const Skeleton& s, int a, int b) { return s.names[a] + "-" + s.names[b]; }

// The SMPL measures need Kinect joints; a skeleton without them gets a note, not an error.
std::optional<DistributionReference> distribution_of(const Corpus& corpus, const std::string& file,
                                                     std::vector<std::string>& notes) {
  try {
    return distribution_reference(ClipSet(corpus, Split::Train), smpl_map(corpus.skeleton, file), file);
  } catch (const InputError& e) {
    notes.push_back(fmt::format("FID_k, FID_g, Div_k, Div_g and PFC are left out: {}", e.what()));
    return std::nullopt;
  }
}

Reference reference_of(const Corpus& corpus, const NoveltyIndex& index, const std::string& file,
                       std::vector<std::string>& notes) {
  const ClipSet training(corpus, Split::Train);
  Reference r;
  for (auto [p, c] : corpus.skeleton.bones()) r.bones.push_back(pair_name(corpus.skeleton, p, c));
  r.bone_lengths_m = reference_bone_lengths(training);
  r.rigid_pairs = rigid_pairs(training);
  for (auto [a, b] : r.rigid_pairs.pairs) r.rigid.push_back(pair_name(corpus.skeleton, a, b));
  const std::vector<int> feet = foot_joints(corpus.skeleton);
  for (int j : feet) r.foot_joints.push_back(corpus.skeleton.names[j]);
  r.feet = floor_contact(training, feet);
  r.energy_mps = mean_joint_speed(training);
  r.freeze_below_mps = kFreezeFraction * r.energy_mps;
  r.novelty_windows = index.count();
  r.novelty = index.options;
  r.distribution = distribution_of(corpus, file, notes);
  return r;
}

// per_minute: generated methods get their figures minute by minute too (real held-out dance is one figure).
MotionFigures measure(const Generated& g, const Reference& ref, const NoveltyIndex& index, bool per_minute) {
  const ClipSet all(g.clips);
  MotionFigures m;
  m.clips = g.clips.size();
  for (const Clip& c : g.clips) m.seconds += c.seconds();
  m.bones = bone_deviation(all, ref.bone_lengths_m);
  m.stretch = distance_deviation(all, ref.rigid_pairs.pairs, ref.rigid_pairs.length_m);
  m.energy = motion_energy(all, ref.freeze_below_mps);
  m.jerk_mps3 = mean_jerk(all);
  m.feet = foot_skating(all, ref.feet);
  m.diversity = diversity(g.by_prime());
  m.novelty = novelty(all, index);
  if (ref.distribution) m.distribution = distribution(all, *ref.distribution);
  if (per_minute)
    m.minutes = over_minutes(all, {ref.rigid_pairs, ref.freeze_below_mps, ref.feet, index,
                                   ref.distribution ? &*ref.distribution : nullptr});
  return m;
}

std::string network_label(const model::Model& m, const char* mdn, const char* mse) {
  return m.network.layout.config.head == nn::HeadKind::Mdn ? mdn : mse;
}

}  // namespace

void Settings::validate() const {
  if (primes < 1 || primes > 1000) throw ParameterError(fmt::format("--primes: {} is not between 1 and 1000", primes));
  if (!(seconds > 0) || !std::isfinite(seconds) || seconds > 3600)
    throw ParameterError(fmt::format("--seconds: {} must be more than 0 and at most 3600", seconds));
  if (!(prime_seconds > 0) || !std::isfinite(prime_seconds) || prime_seconds > 600)
    throw ParameterError(fmt::format("--prime-seconds: {} must be more than 0 and at most 600", prime_seconds));
  if (variations < 1 || variations > 64)
    throw ParameterError(fmt::format("--variations: {} is not between 1 and 64", variations));
  if (checkpoint != "best" && checkpoint != "latest")
    throw ParameterError(fmt::format("--checkpoint: '{}' is not best or latest", checkpoint));
  generation_settings(*this, 1, seed).validate();  // the sampling controls, named as chor generate names them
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

Clip constant_velocity_continuation(const Clip& prime, std::size_t frames) {
  if (prime.frames() < 2) throw std::invalid_argument("constant velocity needs a prime of two frames or more");
  Clip c;
  c.name = prime.name + "-constant-velocity";
  c.skeleton = prime.skeleton;
  c.fps = prime.fps;
  c.source = {"constant velocity (eq. 7)", "generated", prime.fps, 0};
  const std::size_t values = prime.joints() * 3;
  const float* before = prime.frame(prime.frames() - 2);
  const float* last = prime.frame(prime.frames() - 1);
  c.positions.resize(frames * values);
  // The recurrence's closed form, x_{n-1} + (t + 1) v: no rounding piles up over a minute.
  for (std::size_t t = 0; t < frames; ++t)
    for (std::size_t i = 0; i < values; ++i)
      c.positions[t * values + i] =
          static_cast<float>(last[i] + static_cast<double>(t + 1) * (static_cast<double>(last[i]) - before[i]));
  return c;
}

namespace {

// The runs and the corpus, checked to fit each other.
struct Loaded {
  model::Model model;
  std::optional<model::Model> baseline, paper;
  Corpus corpus;
  std::string corpus_file;
};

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

// Where each method's figures are gathered, against one reference.
class Measurer {
 public:
  Measurer(Report& report, const Corpus& corpus, const std::string& file,
           const std::function<void(const std::string&)>& progress)
      : report_(report), progress_(progress) {
    say("reference: bone lengths, rigid pairs, floor, energy, novelty and feature windows of the training frames");
    index_ = novelty_index(ClipSet(corpus, Split::Train));
    report_.reference = reference_of(corpus, index_, file, report_.notes);
  }
  void say(const std::string& line) const {
    if (progress_) progress_(line);
  }
  void add(std::string key, std::string label, std::string run, std::optional<Validation> v, const Generated& g,
           bool per_minute = true) {
    say(fmt::format("measuring {}", label));
    report_.methods.push_back(
        {std::move(key), std::move(label), std::move(run), v, measure(g, report_.reference, index_, per_minute)});
  }

 private:
  Report& report_;
  const std::function<void(const std::string&)>& progress_;
  NoveltyIndex index_;
};

// A trained run generating from the primes, measured.
void add_network(Measurer& m, const char* key, const std::string& label, const model::Model& net,
                 const Corpus& corpus, const std::vector<Clip>& primes, const Settings& s, long frames) {
  m.say(fmt::format("validation NLL of {}", net.run.string()));
  const Validation v = validate_network(net, corpus);
  m.say(fmt::format("generating {} prime(s) x {} variation(s) x {} frames with {}", primes.size(), s.variations, frames,
                    net.run.string()));
  m.add(key, label, net.run.string(), v, generate_from(net, primes, s, frames));
}

// The MSE LSTM (--baseline) and the paper's plain setup (--paper), where given.
void add_comparisons(Measurer& m, const Loaded& l, const std::vector<Clip>& primes, const Settings& s, long frames,
                     std::vector<std::string>& notes) {
  if (l.baseline) {
    add_network(m, "mse_baseline", network_label(*l.baseline, "baseline (MDN head)", "MSE LSTM"), *l.baseline, l.corpus,
                primes, s, frames);
    if (l.baseline->network.layout.config.head != nn::HeadKind::Mse)
      notes.push_back(fmt::format("the baseline {} has an MDN head, not the MSE one of chor train --loss mse",
                                  l.baseline->run.string()));
  } else {
    notes.push_back("no --baseline given: the MSE-LSTM baseline (a run of chor train --loss mse) is skipped");
  }
  if (!l.paper) return;
  // The paper samples the mixture as it is: no temperature, widths as learned, independent draws, no projection.
  Settings plain = s;
  plain.sampling = {};
  plain.rigid = plain.hold_bones = plain.plant_feet = false;
  add_network(m, "paper", network_label(*l.paper, "paper's setup", "paper's setup (MSE head)"), *l.paper, l.corpus,
              primes, plain, frames);
  if (l.paper->coords != Coordinates::World)
    notes.push_back(fmt::format("the paper's setup {} is not in world coordinates, as the paper's is",
                                l.paper->run.string()));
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
  r.settings = s;
  r.date = today();
  const std::size_t prime_frames = std::max(generate::kMinPrimeFrames, window_frames(r.fps, s.prime_seconds));
  const long frames = static_cast<long>(window_frames(r.fps, s.seconds));
  r.primes = pick_primes(l.corpus, s, prime_frames, l.corpus_file);
  std::vector<Clip> primes;
  for (const Prime& p : r.primes) primes.push_back(slice_frames(l.corpus.clips[p.index].clip, p.begin, p.end));

  Measurer m(r, l.corpus, l.corpus_file, progress);
  add_network(m, "model", network_label(l.model, "MDN model", "model (MSE head)"), l.model, l.corpus, primes, s,
              frames);
  add_comparisons(m, l, primes, s, frames, r.notes);
  m.add("constant_velocity", "constant velocity", "",
        validate_constant_velocity(l.model, l.corpus, *r.methods.front().validation),
        constant_velocity_from(primes, s, frames));
  m.add("real", "real held-out", "", std::nullopt, real_dance(l.corpus, frames), false);
  r.notes.push_back("deterministic methods (MSE LSTM, constant velocity) give identical variations: diversity 0");
  r.notes.push_back(
      fmt::format("real held-out: the corpus's {} validation clip(s), each cut to {:g} s; its diversity "
                  "is between different clips (the level of unrelated dance)",
                  l.corpus.clip_count(Split::Validation), s.seconds));
  r.targets = targets_of(r);
  return r;
}

// ---------------------------------------------------------------- JSON

namespace {

json number(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

json numbers(const std::vector<double>& values, double scale = 1) {
  json a = json::array();
  for (double v : values) a.push_back(number(v * scale));
  return a;
}

json to_json(const Validation& v) {
  return {{"nll_per_frame", number(v.nll_per_frame)},
          {"nll_per_dim", number(v.nll_per_dim)},
          {"mse", number(v.mse)},
          {"windows", v.windows},
          {"window_frames", v.window_frames}};
}

json to_json(const DistanceDeviation& d) {
  return {{"mean_cm", number(d.mean_m * 100)},
          {"mean_percent", number(d.mean_percent)},
          {"p95_cm", number(d.p95_m * 100)},
          {"window_s", d.window_s},
          {"over_time_cm", numbers(d.over_time_m, 100)}};
}

json to_json(const Distribution& d) {
  return {{"windows", d.windows},     {"fid_k", number(d.fid_k)}, {"fid_g", number(d.fid_g)},
          {"div_k", number(d.div_k)}, {"div_g", number(d.div_g)}, {"pfc", number(d.pfc)}};
}

json to_json(const MotionFigures& m) {
  json j = {
      {"clips", m.clips},
      {"seconds", m.seconds},
      {"bone_deviation", to_json(m.bones)},
      {"rigid_stretch", to_json(m.stretch)},
      {"energy",
       {{"mean_mps", number(m.energy.mean_mps)},
        {"min_window_mps", number(m.energy.min_window_mps)},
        {"frozen_fraction", number(m.energy.frozen_fraction)},
        {"freeze_below_mps", number(m.energy.freeze_below_mps)},
        {"windows", m.energy.windows},
        {"window_s", m.energy.window_s},
        {"over_time_mps", numbers(m.energy.over_time_mps)}}},
      {"jerk_mps3", number(m.jerk_mps3)},
      {"foot_skating", {{"fraction", number(m.feet.fraction)}, {"contact_fraction", number(m.feet.contact_fraction)}}},
      {"diversity", nullptr},
      {"novelty", nullptr},
      {"distribution", m.distribution ? to_json(*m.distribution) : json(nullptr)},
      {"over_minutes", nullptr}};
  if (!m.minutes.empty()) {
    j["over_minutes"] = json::array();
    for (const MinuteFigures& minute : m.minutes) j["over_minutes"].push_back(to_json(minute));
  }
  if (m.diversity)
    j["diversity"] = {{"mean_m", number(m.diversity->mean_m)},
                      {"pairs", m.diversity->pairs},
                      {"window_s", m.diversity->window_s},
                      {"over_time_m", numbers(m.diversity->over_time_m)}};
  if (m.novelty)
    j["novelty"] = {{"mean_m", number(m.novelty->mean_m)},
                    {"median_m", number(m.novelty->median_m)},
                    {"min_m", number(m.novelty->min_m)},
                    {"windows", m.novelty->queries}};
  return j;
}

json to_json(const DistributionReference& d) {
  json smpl = json::object();
  for (std::size_t s = 0; s < kSmplJoints; ++s) smpl[kSmplJointNames[s]] = smpl_source_names(s);
  return {{"window_s", d.options.window_s},
          {"hop_s", d.options.hop_s},
          {"training_windows", d.windows},
          {"min_feature_std", kMinFeatureStd},
          {"div_k", number(d.div_k)},
          {"div_g", number(d.div_g)},
          {"pfc", number(d.pfc)},
          {"halves",
           {{"windows", {d.halves_windows[0], d.halves_windows[1]}},
            {"fid_k", number(d.halves_fid_k)},
            {"fid_g", number(d.halves_fid_g)}}},
          {"smpl_from", smpl}};
}

json to_json(const Reference& r) {
  json bones = json::object();
  for (std::size_t b = 0; b < r.bones.size(); ++b) bones[r.bones[b]] = number(r.bone_lengths_m[b]);
  json rigid = json::object(), spread = json::object();
  for (std::size_t p = 0; p < r.rigid.size(); ++p) {
    rigid[r.rigid[p]] = number(r.rigid_pairs.length_m[p]);
    spread[r.rigid[p]] = number(r.rigid_pairs.spread[p]);
  }
  json floor = json::object();
  for (std::size_t f = 0; f < r.foot_joints.size(); ++f) floor[r.foot_joints[f]] = number(r.feet.floor_m[f]);
  return {{"from", "training frames"},
          {"bone_lengths_m", bones},
          {"rigid_pairs_m", rigid},
          {"rigid_pair_spread", spread},
          {"rigid_max_spread", kRigidSpread},
          {"foot_floor_m", floor},
          {"foot_contact_margin_m", r.feet.margin_m},
          {"foot_slide_mps", r.feet.slide_mps},
          {"energy_mps", number(r.energy_mps)},
          {"freeze_below_mps", number(r.freeze_below_mps)},
          {"novelty",
           {{"training_windows", r.novelty_windows},
            {"window_s", r.novelty.window_s},
            {"frame_step", r.novelty.frame_step}}},
          {"distribution", r.distribution ? to_json(*r.distribution) : json(nullptr)}};
}

}  // namespace

json to_json(const Report& r) {
  json primes = json::array();
  for (const Prime& p : r.primes) primes.push_back({{"clip", p.clip}, {"frames", {p.begin, p.end}}});
  json methods = json::object();
  for (const Method& m : r.methods) {
    json j = {{"label", m.label}, {"run", m.run.empty() ? json(nullptr) : json(m.run)}, {"validation", nullptr}};
    if (m.validation) j["validation"] = to_json(*m.validation);
    j.update(to_json(m.motion));
    methods[m.key] = j;
  }
  const Settings& s = r.settings;
  json targets = json::array();
  for (const TargetCheck& t : r.targets) targets.push_back(to_json(t));
  return {{"format", "chor.eval"},
          {"version", 1},
          {"model", {{"run", r.model_run}, {"checkpoint", r.checkpoint}, {"step", r.step}}},
          {"corpus", r.corpus},
          {"date", r.date},
          {"fps", r.fps},
          {"settings",
           {{"primes", s.primes},
            {"prime_seconds", s.prime_seconds},
            {"seconds", s.seconds},
            {"variations", s.variations},
            {"seed", s.seed},
            {"sampling", generate::sampling_to_json(s.sampling)},
            {"hold_bones", s.hold_bones},
            {"rigid", s.rigid},
            {"plant_feet", s.plant_feet}}},
          {"primes", primes},
          {"reference", to_json(r.reference)},
          {"methods", methods},
          {"targets", {{"method", "model"}, {"against", "real"}, {"minute_s", 60}, {"checks", targets}}},
          {"notes", r.notes}};
}

}  // namespace chor::eval
