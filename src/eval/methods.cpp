// chor eval's methods: the clips each one dances from the primes (the model
// and the baselines generating, constant velocity extrapolating, real
// held-out dance cut to length), their validation, and their figures.
#include "eval/methods.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "common/errors.hpp"
#include "train/train_config.hpp"
#include "train/validation.hpp"
#include "train/windows.hpp"

namespace chor::eval {

namespace {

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
  m.grounding = grounding(all);
  m.diversity = diversity(g.by_prime());
  m.novelty = novelty(all, index);
  if (ref.distribution) m.distribution = distribution(all, *ref.distribution);
  if (per_minute)
    m.minutes = over_minutes(all, {ref.rigid_pairs, ref.freeze_below_mps, ref.feet, index,
                                   ref.distribution ? &*ref.distribution : nullptr});
  return m;
}

}  // namespace

std::vector<ClipSet> Generated::by_prime() const {
  std::vector<ClipSet> groups;
  for (std::size_t first = 0; first < clips.size(); first += variations) {
    ClipSet g;
    for (std::size_t k = first; k < std::min(clips.size(), first + variations); ++k) g.clips.push_back(&clips[k]);
    groups.push_back(std::move(g));
  }
  return groups;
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

// Prime i's: the eval's generation settings, `frames` long, drawn from `seed`, without the prime.
generate::Settings generation_settings(const Settings& s, long frames, std::uint64_t seed) {
  generate::Settings g = s.generation;
  g.frames = frames;
  g.seed = seed;
  g.include_prime = false;  // the figures measure what follows the prime
  return g;
}

Generated generate_from(const model::Model& model, const std::vector<Clip>& primes, const Settings& s, long frames) {
  Generated g;
  g.variations = static_cast<std::size_t>(s.generation.variations);
  for (std::size_t i = 0; i < primes.size(); ++i) {
    // Prime i samples with seed S + i: unrelated draws for each prime, all from one --seed.
    auto clips =
        generate::continuations(model, primes[i], generation_settings(s, frames, s.generation.seed + i));
    for (Clip& c : clips) g.clips.push_back(std::move(c));
  }
  return g;
}

Generated constant_velocity_from(const std::vector<Clip>& primes, const Settings& s, long frames) {
  Generated g;
  g.variations = static_cast<std::size_t>(s.generation.variations);
  for (const Clip& p : primes) {
    const Clip c = constant_velocity_continuation(p, static_cast<std::size_t>(frames));
    for (int k = 0; k < s.generation.variations; ++k) g.clips.push_back(c);  // deterministic: K identical variations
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

std::string network_label(const model::Model& m, const char* mdn, const char* mse) {
  return m.network.layout.config.head == nn::HeadKind::Mdn ? mdn : mse;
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

Measurer::Measurer(Report& report, const Corpus& corpus, const std::string& file, long frames,
                   const std::function<void(const std::string&)>& progress)
    : report_(report), progress_(progress), training_(corpus, Split::Train), held_out_(real_dance(corpus, frames)) {
  say("reference: bone lengths, rigid pairs, floor, energy, novelty and feature windows of the training frames");
  index_ = novelty_index(ClipSet(corpus, Split::Train));
  report_.reference = reference_of(corpus, index_, file, report_.notes);
}

void Measurer::add(std::string key, std::string label, std::string run, std::optional<Validation> v,
                   const Generated& g, bool per_minute) {
  say(fmt::format("measuring {}", label));
  MotionFigures figures = measure(g, report_.reference, index_, per_minute);
  // Real held-out dance is held to other real takes: the training clips against the same windows.
  const bool real = key == "real";
  figures.classifier = two_sample_test(real ? training_ : ClipSet(g.clips), ClipSet(held_out_.clips),
                                       report_.reference.classifier);
  report_.methods.push_back({std::move(key), std::move(label), std::move(run), v, std::move(figures)});
}

// A trained run generating from the primes, measured.
void add_network(Measurer& m, const char* key, const std::string& label, const model::Model& net,
                 const Corpus& corpus, const std::vector<Clip>& primes, const Settings& s, long frames) {
  m.say(fmt::format("validation NLL of {}", net.run.string()));
  const Validation v = validate_network(net, corpus);
  m.say(fmt::format("generating {} prime(s) x {} variation(s) x {} frames with {}", primes.size(), s.generation.variations, frames,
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
  plain.generation.sampling = {};
  plain.generation.rigid = plain.generation.hold_bones = plain.generation.plant_feet = false;
  add_network(m, "paper", network_label(*l.paper, "paper's setup", "paper's setup (MSE head)"), *l.paper, l.corpus,
              primes, plain, frames);
  if (l.paper->coords != Coordinates::World)
    notes.push_back(fmt::format("the paper's setup {} is not in world coordinates, as the paper's is",
                                l.paper->run.string()));
}

}  // namespace chor::eval
