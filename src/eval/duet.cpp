#include "eval/duet.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "common/errors.hpp"
#include "eval/metrics.hpp"
#include "generate/partner.hpp"
#include "motion/corpus.hpp"
#include "motion/couple_clip.hpp"

namespace chor::eval {

namespace fs = std::filesystem;
using nlohmann::json;

void DuetSettings::validate() const {
  if (generation.variations < 1 || generation.variations > 8)
    throw ParameterError("--variations: must be between 1 and 8");
  if (!(start_seconds > 0) || start_seconds > 60) throw ParameterError("--start-seconds: must be above 0 and at most 60");
  if (!(max_seconds > start_seconds) || max_seconds > 3600)
    throw ParameterError("--seconds: must be longer than --start-seconds and at most 3600");
  generate::Settings checked = generation;
  checked.frames = 1;  // a partner dances its leader's take: the frames asked are not read
  checked.validate();  // the sampling controls and the reach, named as chor generate names them
}

namespace {

// A held-out take: its leader and real follower from the start on, and the follower's start.
struct Take {
  std::string name;
  Clip leader, follower, start;
};

std::vector<Take> held_out_takes(const Corpus& corpus, const std::string& where, int leads, const DuetSettings& s) {
  if (!is_couple(corpus.skeleton))
    throw InputError(where, 0, "skeleton", "chor eval --duet measures a corpus of couples (chor import --couples)");
  std::vector<Take> takes;
  const std::size_t start = std::max<std::size_t>(2, static_cast<std::size_t>(std::lround(s.start_seconds * corpus.fps)));
  const std::size_t most = static_cast<std::size_t>(std::lround(s.max_seconds * corpus.fps));
  for (const CorpusClip& cc : corpus.clips) {
    if (cc.split != Split::Validation || cc.clip.frames() <= start + 2) continue;
    const Clip take = slice_frames(cc.clip, 0, std::min(most, cc.clip.frames()));
    Clip follower = dancer_of(take, 1 - leads);
    takes.push_back({cc.clip.name, dancer_of(take, leads), follower, slice_frames(follower, 0, start)});
  }
  if (takes.empty()) throw InputError(where, 0, "clips", "holds no validation take longer than the partner's start");
  return takes;
}

// Frame-weighted means of the couples' figures.
CoupleStats pooled(const std::vector<CoupleStats>& all) {
  CoupleStats p;
  for (const CoupleStats& c : all) p.frames += c.frames;
  for (const CoupleStats& c : all) {
    const double w = static_cast<double>(c.frames) / static_cast<double>(p.frames);
    p.root_distance_median += w * c.root_distance_median;
    p.root_distance_p5 += w * c.root_distance_p5;
    p.root_distance_p95 += w * c.root_distance_p95;
    p.velocity_coupling += w * c.velocity_coupling;
    p.interpenetration += w * c.interpenetration;
    p.closest_joint_median += w * c.closest_joint_median;
    p.closest_joint_p5 += w * c.closest_joint_p5;
    p.hands_median += w * c.hands_median;
    p.hands_p5 += w * c.hands_p5;
    p.hands_meet_fraction += w * c.hands_meet_fraction;
  }
  return p;
}

// What the followers are measured against: the real followers' rigid distances and floor, the real
// held-out followers from the partner's start on, and the training takes' followers.
struct Reference {
  RigidPairs rigid;
  FootContact feet;
  std::vector<Clip> held_out, training;
};

// Which followers: the real ones (held to the training takes' followers), danced ones (held to the real
// ones), or the real ones shuffled across takes (no test: they are the real windows themselves).
enum class Followers { Real, Danced, Shuffled };

SoloFigures solo_figures(const std::vector<Clip>& followers, const Reference& ref, Followers kind) {
  const ClipSet set(followers);
  SoloFigures f{distance_deviation(set, ref.rigid.pairs, ref.rigid.length_m).mean_m, mean_joint_speed(set),
                mean_jerk(set), foot_skating(set, ref.feet).fraction, grounding(set), std::nullopt};
  if (kind == Followers::Real) f.classifier = two_sample_test(ClipSet(ref.training), set);
  if (kind == Followers::Danced) f.classifier = two_sample_test(set, ClipSet(ref.held_out));
  return f;
}

// The followers of the corpus's training takes, each cut to the most measured.
std::vector<Clip> training_followers(const Corpus& corpus, int leads, const DuetSettings& s) {
  std::vector<Clip> followers;
  const std::size_t most = static_cast<std::size_t>(std::lround(s.max_seconds * corpus.fps));
  for (const CorpusClip& cc : corpus.clips)
    if (cc.split == Split::Train)
      followers.push_back(dancer_of(slice_frames(cc.clip, 0, std::min(most, cc.clip.frames())), 1 - leads));
  return followers;
}

// Couples from `start` on: what the partner danced, not the start it was given.
DuetMethod measure(const std::string& name, const std::vector<std::pair<Clip, Clip>>& couples, std::size_t start,
                   const Reference& ref) {
  std::vector<CoupleStats> stats;
  std::vector<Clip> followers;
  for (const auto& [leader, follower] : couples) {
    const std::size_t end = std::min(leader.frames(), follower.frames());
    const Clip l = slice_frames(leader, start, end), f = slice_frames(follower, start, end);
    stats.push_back(couple_stats(l, f, name));
    followers.push_back(f);
  }
  const Followers kind = name == "real"                   ? Followers::Real
                         : name.starts_with("shuffled") ? Followers::Shuffled
                                                        : Followers::Danced;
  return {name, couples.size(), pooled(stats), solo_figures(followers, ref, kind)};
}

// Each take's leader with K partners danced by `run`.
model::Model partner_run(const fs::path& run, const std::string& checkpoint) {
  model::Model model = model::load_run(run, checkpoint);
  if (!model.partner)
    throw InputError((run / "config.json").string(), 0, "kind", "chor eval --duet measures a partner model");
  return model;
}

std::vector<std::pair<Clip, Clip>> danced(const model::Model& model, const std::vector<Take>& takes,
                                          const DuetSettings& s) {
  std::vector<std::pair<Clip, Clip>> couples;
  for (std::size_t i = 0; i < takes.size(); ++i) {
    generate::Settings g = s.generation;
    g.seed = s.generation.seed + i;
    for (Clip& p : generate::partners(model, takes[i].leader, takes[i].start, g)) couples.emplace_back(takes[i].leader, p);
  }
  return couples;
}

// Take i's leader with take i+1's real follower, moved over the floor so
// that it starts where it stood from its own leader.
std::vector<std::pair<Clip, Clip>> shuffled(const std::vector<Take>& takes) {
  std::vector<std::pair<Clip, Clip>> couples;
  if (takes.size() < 2) return couples;
  const int root = root_joint(takes[0].leader.skeleton);
  for (std::size_t i = 0; i < takes.size(); ++i) {
    const Take& other = takes[(i + 1) % takes.size()];
    Clip f = other.follower;
    const float dx = takes[i].leader.frame(0)[3 * root] - other.leader.frame(0)[3 * root];
    const float dz = takes[i].leader.frame(0)[3 * root + 2] - other.leader.frame(0)[3 * root + 2];
    for (std::size_t v = 0; v < f.positions.size(); v += 3) f.positions[v] += dx, f.positions[v + 2] += dz;
    couples.emplace_back(takes[i].leader, std::move(f));
  }
  return couples;
}

}  // namespace

DuetReport evaluate_duet(const fs::path& model, const std::optional<fs::path>& zeroed, const fs::path& corpus_path,
                         const DuetSettings& settings) {
  settings.validate();
  const Corpus corpus = load_corpus(corpus_path);
  const model::Model m = partner_run(model, settings.checkpoint);
  const std::vector<Take> takes = held_out_takes(corpus, corpus_path.string(), m.partner->leader, settings);
  DuetReport r{model.string(), corpus_path.string(), zeroed ? zeroed->string() : "", settings, m.checkpoint, {}, {}};
  std::vector<std::pair<Clip, Clip>> real;
  std::vector<Clip> followers;
  for (const Take& t : takes) {
    r.takes.push_back(t.name);
    real.emplace_back(t.leader, t.follower);
    followers.push_back(t.follower);
  }
  const ClipSet reference(followers);
  Reference ref{rigid_pairs(reference), floor_contact(reference, foot_joints(m.skeleton)), {}, {}};
  const std::size_t start = takes[0].start.frames();
  for (const Clip& f : followers) ref.held_out.push_back(slice_frames(f, start, f.frames()));
  ref.training = training_followers(corpus, m.partner->leader, settings);
  r.methods.push_back(measure("real", real, start, ref));
  r.methods.push_back(measure("model", danced(m, takes, settings), start, ref));
  if (zeroed)
    r.methods.push_back(measure("leader zeroed (baseline 1)",
                                danced(partner_run(*zeroed, settings.checkpoint), takes, settings), start, ref));
  if (takes.size() > 1) r.methods.push_back(measure("shuffled partners (baseline 2)", shuffled(takes), start, ref));
  return r;
}

namespace {

const DuetMethod* method_named(const DuetReport& r, const std::string& prefix) {
  for (const DuetMethod& m : r.methods)
    if (m.name.starts_with(prefix)) return &m;
  return nullptr;
}

}  // namespace

std::vector<DuetTarget> duet_targets(const DuetReport& r) {
  const DuetMethod* real = method_named(r, "real");
  const DuetMethod* model = method_named(r, "model");
  if (!real || !model) return {};
  const CoupleStats &m = model->couple, &c = real->couple;
  const SoloFigures &f = model->follower, &rf = real->follower;
  std::vector<DuetTarget> t = {
      {"root distance median (m)", "within 0.5x-2x real", m.root_distance_median, 2 * c.root_distance_median,
       m.root_distance_median >= 0.5 * c.root_distance_median && m.root_distance_median <= 2 * c.root_distance_median},
      {"root distance 95th pct (m)", "at most 2x real", m.root_distance_p95, 2 * c.root_distance_p95,
       m.root_distance_p95 <= 2 * c.root_distance_p95},
      {"speed coupling", "at least half real's", m.velocity_coupling, 0.5 * c.velocity_coupling,
       m.velocity_coupling >= 0.5 * c.velocity_coupling},
      {"interpenetration", "at most 2x real + 1 %", m.interpenetration, 2 * c.interpenetration + 0.01,
       m.interpenetration <= 2 * c.interpenetration + 0.01},
      {"follower: rigid stretch (m)", "at most 2x real", f.stretch_m, 2 * rf.stretch_m, f.stretch_m <= 2 * rf.stretch_m},
      {"follower: joint speed (m/s)", "within 0.7x-1.5x real", f.speed_mps, 1.5 * rf.speed_mps,
       f.speed_mps >= 0.7 * rf.speed_mps && f.speed_mps <= 1.5 * rf.speed_mps},
      {"follower: jerk (m/s^3)", "at most 2x real", f.jerk_mps3, 2 * rf.jerk_mps3, f.jerk_mps3 <= 2 * rf.jerk_mps3},
      {"follower: foot skating", "at most 1.5x real", f.skating, 1.5 * rf.skating, f.skating <= 1.5 * rf.skating}};
  // Listening: nearer its leader than baseline 1, and moving more with it.
  if (const DuetMethod* deaf = method_named(r, "leader zeroed")) {
    t.push_back({"root distance median vs baseline 1 (m)", "below baseline 1's", m.root_distance_median,
                 deaf->couple.root_distance_median, m.root_distance_median < deaf->couple.root_distance_median});
    t.push_back({"speed coupling vs baseline 1", "above baseline 1's", m.velocity_coupling,
                 deaf->couple.velocity_coupling, m.velocity_coupling > deaf->couple.velocity_coupling});
  }
  return t;
}

json to_json(const DuetReport& r) {
  json methods = json::object();
  for (const DuetMethod& m : r.methods) {
    const CoupleStats& c = m.couple;
    methods[m.name] = {
        {"couples", m.couples},
        {"frames", c.frames},
        {"root_distance_m", {{"median", c.root_distance_median}, {"p5", c.root_distance_p5}, {"p95", c.root_distance_p95}}},
        {"velocity_coupling", c.velocity_coupling},
        {"interpenetration", c.interpenetration},
        {"closest_joint_m", {{"median", c.closest_joint_median}, {"p5", c.closest_joint_p5}}},
        {"hands_m", {{"median", c.hands_median}, {"p5", c.hands_p5}, {"meet_fraction", c.hands_meet_fraction}}},
        {"follower",
         {{"stretch_m", m.follower.stretch_m}, {"speed_mps", m.follower.speed_mps},
          {"jerk_mps3", m.follower.jerk_mps3}, {"foot_skating", m.follower.skating},
          {"grounding", to_json(m.follower.ground)},
          {"classifier", m.follower.classifier ? to_json(*m.follower.classifier) : json(nullptr)}}}};
  }
  json targets = json::array();
  for (const DuetTarget& t : duet_targets(r))
    targets.push_back({{"measure", t.measure}, {"bound", t.bound}, {"value", t.value}, {"limit", t.limit}, {"met", t.met}});
  json settings = {{"start_seconds", r.settings.start_seconds}, {"seconds", r.settings.max_seconds}};
  settings.update(generate::to_json(r.settings.generation));  // variations, seed, sampling, ... (settings.hpp)
  settings.erase("frames");  // each take's leader's, not a setting
  settings.erase("include_prime");
  settings["classifier"] = to_json(ClassifierOptions{});  // how the followers' two-sample tests ran
  // The checkpoint read, not the one asked for: "latest" where a run without a best fell back to it.
  return {{"format", "chor.duet-eval"}, {"version", 1},          {"model", r.model},       {"checkpoint", r.checkpoint},
          {"corpus", r.corpus},         {"baseline", r.baseline}, {"settings", settings}, {"takes", r.takes},
          {"methods", methods},         {"targets", targets}};
}

}  // namespace chor::eval
