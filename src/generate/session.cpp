#include "generate/session.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <type_traits>

#include <fmt/format.h>

#include "common/atomic_file.hpp"
#include "common/errors.hpp"
#include "common/fnv1a.hpp"
#include "generate/partner.hpp"
#include "motion/bvh.hpp"
#include "motion/clip_store.hpp"
#include "motion/couple_clip.hpp"
#include "nn/lstm_kernels.hpp"

namespace chor::generate {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {


std::string absolute_path(const fs::path& p) {
  return p.empty() ? std::string() : fs::absolute(p).lexically_normal().string();
}

// FNV-1a 64 of the parameters' bytes: names the weights a part was made with,
// so that replay can tell a retrained run from a changed computation.
std::string parameters_fingerprint(const model::Model& model) {
  const auto& params = model.network.params;
  return fmt::format("{:016x}", fnv1a(params.data(), params.size() * sizeof(float)));
}

// Which products a generation runs here: their last bits differ.
std::string kernels_used(const model::Model& model) {
  return nn::kernels::applies(model.network.layout.config.hidden) ? "avx512" : "blas";
}


// The clips one after the other, frame-wise (all on the model's skeleton and rate).
Clip concatenate(const std::vector<const Clip*>& clips, const std::string& name) {
  Clip out;
  out.name = name;
  out.skeleton = clips.front()->skeleton;
  out.fps = clips.front()->fps;
  out.source = {"", "session", out.fps, 0};
  const bool all_tracked =
      std::all_of(clips.begin(), clips.end(), [](const Clip* c) { return !c->confidence.empty(); });
  for (const Clip* c : clips) {
    out.positions.insert(out.positions.end(), c->positions.begin(), c->positions.end());
    if (all_tracked) out.confidence.insert(out.confidence.end(), c->confidence.begin(), c->confidence.end());
  }
  return out;
}

bool same_bits(const std::vector<float>& a, const std::vector<float>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

// Where two equally long clips first part, and by how much at most.
std::string difference(const std::vector<float>& want, const std::vector<float>& got, std::size_t values) {
  if (want.size() != got.size()) return fmt::format("{} values, not {}", got.size(), want.size());
  std::size_t first = want.size();
  double worst = 0;
  for (std::size_t i = 0; i < want.size(); ++i)
    if (std::memcmp(&want[i], &got[i], sizeof(float)) != 0) {
      first = std::min(first, i);
      worst = std::max(worst, std::abs(static_cast<double>(want[i]) - got[i]));
    }
  return fmt::format("differs from frame {} on (largest difference {:.3g} mm)", first / values, worst * 1000);
}

// ------------------------------------------------------------------ writing

void write_manifest(const Session& s) { write_file_atomic(s.manifest(), session_to_json(s).dump(1) + "\n"); }

// Adds a part whose clips are already on disk: the manifest names it only once
// it is written, and a manifest that fails to write leaves the session as it was.
void commit(Session& s, Part part) {
  s.parts.push_back(std::move(part));
  try {
    write_manifest(s);
  } catch (...) {
    s.parts.pop_back();
    throw;
  }
}

const char* kind_of(const model::Model& model) { return model.partner ? "partner" : "solo"; }

}  // namespace

void check_session_model(const Session& s, const model::Model& model) {
  if (model.fps != s.fps || model.skeleton.size() != s.joints)
    throw InputError(s.manifest().string(), 0, "model.run",
                     fmt::format("{} makes {} joints at {:g} fps; the session holds {} at {:g}", model.run.string(),
                                 model.skeleton.size(), model.fps, s.joints, s.fps));
  if (model.partner.has_value() != (s.mode == SessionMode::Duet))  // another model, or the run retrained as the other kind
    throw InputError(s.manifest().string(), 0, "model.run",
                     fmt::format("{} is a {} model; a {} session needs a {} one", model.run.string(),
                                 kind_of(model), to_string(s.mode), model.partner ? "solo" : "partner"));
}

namespace {

// A partner model dances duets only, and duets need one.
void check_mode_for(const model::Model& model, SessionMode mode) {
  if (model.partner && mode != SessionMode::Duet)
    throw ParameterError(fmt::format("--mode {}: --model {} is a partner model, which dances with a leader; give "
                                     "--mode duet (or a solo model)",
                                     to_string(mode), model.run.string()));
  if (!model.partner && mode == SessionMode::Duet)
    throw ParameterError(fmt::format("--mode duet: --model {} is a solo model; a duet needs a partner model (chor "
                                     "train --partner on a corpus of couples)",
                                     model.run.string()));
}

void append_human(Session& s, Clip clip, const PhraseSource& phrase) {
  Part p;
  p.id = s.next_id();
  p.kind = PartKind::Human;
  p.frames = clip.frames();
  p.clip = "parts/" + p.id + ".json";
  p.phrase = phrase;
  p.phrase->file = absolute_path(phrase.file);
  p.phrase->joint_map = absolute_path(phrase.joint_map);
  clip.name = p.id;
  save_clip(clip, s.dir / "parts");
  p.chosen_clip = std::move(clip);
  commit(s, std::move(p));
}

GenerationRecord describe_generation(const Session& s, const model::Model& model, const Settings& settings,
                                     const Clip& prime, const std::vector<std::size_t>& primers) {
  GenerationRecord g;
  g.run = absolute_path(model.run);
  g.checkpoint = model.checkpoint;
  g.step = model.network.step;
  g.parameters = parameters_fingerprint(model);
  for (std::size_t i : primers) g.primed_by.push_back(s.parts[i].id);
  g.prime_frames = prime.frames();
  g.settings = settings;
  g.threads = omp_get_max_threads();
  g.precision = precision_used(model, settings.bf16);
  g.kernels = kernels_used(model);
  if (s.mode == SessionMode::Duet) g.partner_start = duet_start(s, s.parts.size());
  return g;
}

Clip prime_of(const Session& s, const std::vector<std::size_t>& primers) {
  std::vector<const Clip*> clips;
  for (std::size_t i : primers) clips.push_back(&s.parts[i].chosen_clip);
  return concatenate(clips, "prime");
}

// The duet partner's start as `start` says, from the parts before `index`.
Clip start_clip(const Session& s, std::size_t index, const PartnerStart& start) {
  const Clip& leader = s.parts[index - 1].chosen_clip;
  if (start.from == "facing") return facing_start(leader, start.frames);
  return continuing_start(s.parts[index - 3].chosen_clip, s.parts[index - 2].chosen_clip, leader, start.frames);
}

// A model part's candidates: continuations of the prime, or a duet's partners for it as leader.
std::vector<Clip> dance(const Session& s, const model::Model& model, const Clip& prime, const GenerationRecord& g,
                        std::size_t index, const Progress& progress = {}) {
  if (s.mode != SessionMode::Duet) return continuations(model, prime, g.settings, progress);
  return partners(model, prime, start_clip(s, index, *g.partner_start), g.settings, progress);
}

// Runs the generation with the thread count it was made with, then restores ours.
std::vector<Clip> regenerate(const Session& s, const model::Model& model, const Clip& prime, const GenerationRecord& g,
                             std::size_t index) {
  const int ours = omp_get_max_threads();
  omp_set_num_threads(g.threads);
  try {
    std::vector<Clip> clips = dance(s, model, prime, g, index);
    omp_set_num_threads(ours);
    return clips;
  } catch (...) {
    omp_set_num_threads(ours);
    throw;
  }
}

ReplayResult replay_phrase(const model::Model& model, const Part& p) {
  const PhraseSource& src = *p.phrase;
  for (const fs::path& needed : {src.file, src.joint_map})
    if (!needed.empty() && !fs::exists(needed))
      return {p.id, ReplayResult::Unchecked, fmt::format("{} is gone", needed.string())};
  try {
    const Clip again = read_prime(model, src.file, src.range, import_options(src));
    if (same_bits(again.positions, p.chosen_clip.positions))
      return {p.id, ReplayResult::Matches, fmt::format("re-read from {}, bit for bit", src.file.string())};
    return {p.id, ReplayResult::Differs,
            fmt::format("re-read from {}: {}", src.file.string(),
                        difference(p.chosen_clip.positions, again.positions, model.skeleton.size() * 3))};
  } catch (const std::runtime_error& e) {  // InputError, ParameterError: the file changed
    return {p.id, ReplayResult::Differs, fmt::format("reading it again fails: {}", e.what())};
  }
}

ReplayResult replay_generation(const Session& s, const model::Model& model, const std::string& fingerprint, const Part& p,
                               std::size_t index) {
  const GenerationRecord& g = *p.generation;
  if (g.parameters != fingerprint)
    return {p.id, ReplayResult::Differs,
            fmt::format("made by {} ({}, step {}, parameters {}); the run's {} checkpoint is now step {}, "
                        "parameters {}",
                        g.run, g.checkpoint, g.step, g.parameters, model.checkpoint, model.network.step, fingerprint)};
  if (g.precision == "bf16" && !nn::kernels::bf16_available())
    return {p.id, ReplayResult::Differs, "made with bfloat16 products; this CPU has no AVX512_BF16"};
  const Clip prime = prime_of(s, primer_indices(s.mode, index));
  if (prime.frames() != g.prime_frames)
    return {p.id, ReplayResult::Differs,
            fmt::format("primed with {} frames, the parts now hold {}", g.prime_frames, prime.frames())};
  if (g.partner_start)
    if (const PartnerStart now = duet_start(s, index); *g.partner_start != now)
      return {p.id, ReplayResult::Differs,
              fmt::format("started from {} ({} frames); the parts before it now give {} ({} frames)",
                          g.partner_start->from, g.partner_start->frames, now.from, now.frames)};
  const std::vector<Clip> clips = regenerate(s, model, prime, g, index);
  const std::size_t values = model.skeleton.size() * 3;
  for (std::size_t k = 0; k < p.candidates.size(); ++k) {
    const Candidate& c = p.candidates[k];
    const Clip stored = k + 1 == static_cast<std::size_t>(p.chosen) ? p.chosen_clip : load_clip(s.dir / c.clip);
    if (c.sampler_seed != variation_seed(g.settings.seed, static_cast<int>(k)))
      return {p.id, ReplayResult::Differs,
              fmt::format("{}: sampler seed {} is not seed {}'s", c.clip, c.sampler_seed, g.settings.seed)};
    if (!same_bits(stored.positions, clips[k].positions)) {
      const std::string here = kernels_used(model);
      const std::string note =
          g.kernels == here ? "" : fmt::format(" (made with the {} products; here the {} ones run)", g.kernels, here);
      return {p.id, ReplayResult::Differs,
              fmt::format("{} {}{}", c.clip, difference(stored.positions, clips[k].positions, values), note)};
    }
  }
  return {p.id, ReplayResult::Matches,
          fmt::format("{} variation(s) x {} frames regenerated bit for bit", p.candidates.size(), p.frames)};
}

}  // namespace

// -------------------------------------------------------------------- public

SessionMode parse_session_mode(const std::string& text) {
  if (text == "alternating") return SessionMode::Alternating;
  if (text == "reinterpretation") return SessionMode::Reinterpretation;
  if (text == "duet") return SessionMode::Duet;
  throw ParameterError(fmt::format("--mode: '{}' is not alternating, reinterpretation or duet", text));
}

std::string to_string(SessionMode mode) {
  switch (mode) {
    case SessionMode::Alternating: return "alternating";
    case SessionMode::Reinterpretation: return "reinterpretation";
    case SessionMode::Duet: return "duet";
  }
  throw std::logic_error("to_string: not a SessionMode");
}

std::string part_id(std::size_t index) { return fmt::format("{}{}", index % 2 == 0 ? 'A' : 'B', index / 2 + 1); }

std::string Session::next_id() const { return part_id(parts.size()); }

std::vector<std::size_t> primer_indices(SessionMode mode, std::size_t index) {
  if (mode != SessionMode::Alternating) return {index - 1};
  std::vector<std::size_t> all(index);
  for (std::size_t i = 0; i < index; ++i) all[i] = i;
  return all;
}

PartnerStart duet_start(const Session& s, std::size_t index) {
  const Part& leader = s.parts.at(index - 1);
  const auto second = static_cast<std::size_t>(std::lround(kPartnerStartSeconds * s.fps));
  PartnerStart start{"facing", std::min(second, leader.frames - 1)};
  if (index >= 3) {  // B2 on: where B_{i-1} left off
    start.from = s.parts[index - 2].id;
    start.frames = std::min(start.frames, s.parts[index - 2].frames);
  }
  if (start.frames < kMinPrimeFrames)
    throw ParameterError(fmt::format("{}: {}'s {} frames are too short to dance beside: a partner needs a start of {} "
                                     "frames and a frame after it; add a longer phrase",
                                     s.dir.string(), leader.id, leader.frames, kMinPrimeFrames));
  return start;
}

Session create_session(const fs::path& dir, const model::Model& model, SessionMode mode, const PhraseSource& first) {
  check_mode_for(model, mode);
  if (fs::exists(dir / "session.json"))
    throw ParameterError(fmt::format("{} already holds a session (session.json); give another folder", dir.string()));
  Clip phrase = read_prime(model, first.file, first.range, import_options(first));
  Session s;
  s.dir = dir;
  s.mode = mode;
  s.run = absolute_path(model.run);
  s.checkpoint = model.checkpoint;
  s.fps = model.fps;
  s.joints = model.skeleton.size();
  append_human(s, std::move(phrase), first);
  return s;
}

model::Model load_session_model(const Session& s) {
  model::Model model = model::load_run(s.run, s.checkpoint);
  check_session_model(s, model);
  return model;
}

void add_human(Session& s, const model::Model& model, const PhraseSource& phrase) {
  if (!s.next_is_human())
    throw ParameterError(fmt::format("{}: the model's {} comes next (chor session continue), not the artist's",
                                     s.dir.string(), s.next_id()));
  check_session_model(s, model);
  append_human(s, read_prime(model, phrase.file, phrase.range, import_options(phrase)), phrase);
}

void continue_model(Session& s, const model::Model& model, const Settings& asked, const Progress& progress) {
  Settings settings = asked;
  settings.include_prime = false;  // a part holds only its own frames
  if (s.mode == SessionMode::Duet && !s.next_is_human())
    settings.frames = static_cast<long>(s.parts.back().frames);  // B dances beside its A, frame for frame
  settings.validate();
  if (s.next_is_human())
    throw ParameterError(fmt::format("{}: the artist's {} comes next (chor session add), not the model's",
                                     s.dir.string(), s.next_id()));
  check_session_model(s, model);
  const std::vector<std::size_t> primers = primer_indices(s.mode, s.parts.size());
  const Clip prime = prime_of(s, primers);
  Part p;
  p.id = s.next_id();
  p.kind = PartKind::Model;
  p.frames = static_cast<std::size_t>(settings.frames);
  p.generation = describe_generation(s, model, settings, prime, primers);
  std::vector<Clip> clips = dance(s, model, prime, *p.generation, s.parts.size(), progress);
  for (std::size_t k = 0; k < clips.size(); ++k) {
    clips[k].name = fmt::format("{}-var{}", p.id, k + 1);
    save_clip(clips[k], s.dir / "parts");
    p.candidates.push_back({"parts/" + clips[k].name + ".json", static_cast<int>(k) + 1,
                            variation_seed(settings.seed, static_cast<int>(k))});
  }
  p.chosen = 1;
  p.chosen_clip = std::move(clips.front());
  commit(s, std::move(p));
}

namespace {

// Whether a part made so used `id`'s frames as chosen: as its prime or leader, or (a duet) its start.
bool depends_on(const GenerationRecord& g, const std::string& id) {
  return std::count(g.primed_by.begin(), g.primed_by.end(), id) || (g.partner_start && g.partner_start->from == id);
}

}  // namespace

void choose(Session& s, const std::string& id, int variation) {
  const auto it = std::find_if(s.parts.begin(), s.parts.end(), [&](const Part& p) { return p.id == id; });
  if (it == s.parts.end())
    throw ParameterError(fmt::format("choose: {} has no part {} (its parts: A1 to {})", s.dir.string(), id,
                                     s.parts.back().id));
  Part& p = *it;
  if (p.kind == PartKind::Human)
    throw ParameterError(fmt::format("choose: {} is the artist's phrase; only the model's parts have variations", id));
  if (variation < 1 || variation > static_cast<int>(p.candidates.size()))
    throw ParameterError(fmt::format("choose: {} has {} variation(s); {} is not between 1 and {}", id,
                                     p.candidates.size(), variation, p.candidates.size()));
  for (auto later = it + 1; later != s.parts.end(); ++later)
    if (later->generation && depends_on(*later->generation, id))
      throw ParameterError(fmt::format("choose: {} continues {} as chosen (variation {}); it can no longer change",
                                       later->id, id, p.chosen));
  Clip clip = load_clip(s.dir / p.candidates[variation - 1].clip);
  const int before = p.chosen;
  p.chosen = variation;
  try {
    write_manifest(s);
  } catch (...) {
    p.chosen = before;
    throw;
  }
  p.chosen_clip = std::move(clip);
}

std::vector<ExportedClip> export_piece(const Session& s) {
  // Which parts go in which clip: all of them, or the artist's and the model's apart.
  std::vector<std::pair<std::string, std::vector<std::size_t>>> plan;
  std::vector<std::size_t> all, human, model;
  for (std::size_t i = 0; i < s.parts.size(); ++i) {
    all.push_back(i);
    (s.parts[i].kind == PartKind::Human ? human : model).push_back(i);
  }
  const bool duet = s.mode == SessionMode::Duet;
  if (s.mode == SessionMode::Alternating) plan.emplace_back("piece", all);
  else {
    plan.emplace_back(duet ? "leader" : "human", human);
    if (!model.empty()) plan.emplace_back(duet ? "partner" : "model", model);
  }
  std::vector<ExportedClip> out;
  for (const auto& [name, indices] : plan) {
    ExportedClip e;
    std::size_t at = 0;
    for (std::size_t i : indices) {
      e.segments.push_back({s.parts[i].id, at, at + s.parts[i].frames});
      at += s.parts[i].frames;
    }
    e.clip = prime_of(s, indices);
    e.clip.name = name;
    e.clip.source = {absolute_path(s.dir), "session", s.fps, 0};
    out.push_back(std::move(e));
  }
  return out;
}

std::optional<ExportedClip> export_couple(const Session& s, const std::vector<ExportedClip>& exported) {
  if (s.mode != SessionMode::Duet) throw std::logic_error("export_couple: not a duet");
  if (exported.size() < 2) return std::nullopt;
  const ExportedClip& leader = exported[0];
  const ExportedClip& partner = exported[1];
  ExportedClip couple;
  couple.clip = join_dancers(slice_frames(leader.clip, 0, partner.clip.frames()), partner.clip, "couple");
  couple.clip.source = partner.clip.source;
  for (std::size_t k = 0; k < partner.segments.size(); ++k) {  // A_i and B_i over the same frames
    couple.segments.push_back(leader.segments[k]);
    couple.segments.push_back(partner.segments[k]);
  }
  return couple;
}

std::vector<ReplayResult> replay_session(const Session& s, const model::Model& model) {
  check_session_model(s, model);
  std::vector<ReplayResult> results;
  const std::string fingerprint = parameters_fingerprint(model);  // hashes every weight: once a replay
  for (std::size_t i = 0; i < s.parts.size(); ++i) {
    const Part& p = s.parts[i];
    results.push_back(p.kind == PartKind::Human ? replay_phrase(model, p)
                                                : replay_generation(s, model, fingerprint, p, i));
  }
  return results;
}

}  // namespace chor::generate
