#include "generate/session.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <type_traits>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "common/atomic_file.hpp"
#include "common/errors.hpp"
#include "common/fnv1a.hpp"
#include "common/json_field.hpp"
#include "motion/bvh.hpp"
#include "motion/clip_store.hpp"
#include "nn/lstm_kernels.hpp"

namespace chor::generate {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr const char* kFormat = "chor.session";
constexpr int kVersion = 1;

std::string absolute_path(const fs::path& p) {
  return p.empty() ? std::string() : fs::absolute(p).lexically_normal().string();
}

// FNV-1a 64 of the parameters' bytes: names the weights a part was made with,
// so that replay can tell a retrained run from a changed computation.
std::string parameters_fingerprint(const Model& model) {
  const auto& params = model.network.params;
  return fmt::format("{:016x}", fnv1a(params.data(), params.size() * sizeof(float)));
}

// Which products a generation runs here: their last bits differ.
std::string kernels_used(const Model& model) {
  return nn::kernels::applies(model.network.layout.config.hidden) ? "avx512" : "blas";
}

// The parts a model part at `index` is primed with: the whole piece so far,
// or the artist's latest phrase alone.
std::vector<std::size_t> primer_indices(SessionMode mode, std::size_t index) {
  if (mode == SessionMode::Reinterpretation) return {index - 1};
  std::vector<std::size_t> all(index);
  for (std::size_t i = 0; i < index; ++i) all[i] = i;
  return all;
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

// ------------------------------------------------------------------ JSON out

json range_to_json(const FrameRange& r) { return {r.begin, r.end ? json(*r.end) : json(nullptr)}; }

json phrase_to_json(const PhraseSource& p) {
  return {{"path", p.file.string()},
          {"range", range_to_json(p.range)},
          {"import",
           {{"fps_in", p.fps_in},
            {"units", p.units},
            {"joint_map", p.joint_map.empty() ? json(nullptr) : json(p.joint_map.string())}}}};
}

json generation_to_json(const GenerationRecord& g) {
  const Settings& s = g.settings;
  return {{"model", {{"run", g.run}, {"checkpoint", g.checkpoint}, {"step", g.step}, {"parameters", g.parameters}}},
          {"primed_by", g.primed_by},
          {"prime_frames", g.prime_frames},
          {"frames", s.frames},
          {"variations", s.variations},
          {"seed", s.seed},
          {"sampling", sampling_to_json(s.sampling)},
          {"bf16", s.bf16},
          {"hold_bones", s.hold_bones},
          {"rigid", s.rigid},
          {"compute", {{"threads", g.threads}, {"precision", g.precision}, {"kernels", g.kernels}}}};
}

json part_to_json(const Part& p) {
  json j = {{"id", p.id}, {"kind", p.kind == PartKind::Human ? "human" : "model"}, {"frames", p.frames}};
  if (p.kind == PartKind::Human) {
    j["clip"] = p.clip;
    j["provenance"] = phrase_to_json(*p.phrase);
    return j;
  }
  json candidates = json::array();
  for (const Candidate& c : p.candidates)
    candidates.push_back({{"clip", c.clip}, {"variation", c.variation}, {"sampler_seed", c.sampler_seed}});
  j["candidates"] = candidates;
  j["chosen"] = p.chosen;
  j["provenance"] = generation_to_json(*p.generation);
  return j;
}

// ------------------------------------------------------------------- JSON in

// Reads session.json's fields, naming each by its path (parts[2].chosen) in errors.
struct ManifestReader {
  std::string file;

  [[noreturn]] void fail(const std::string& field, const std::string& what) const {
    throw InputError(file, 0, field, what);
  }
  template <typename T>
  T get(const json& object, const std::string& path, const char* key) const {
    const std::string field = path.empty() ? std::string(key) : path + "." + key;
    if (!object.is_object() || !object.contains(key)) fail(field, "missing");
    return json_value<T>(object.at(key), file, field);
  }
  long positive(const json& object, const std::string& path, const char* key) const {
    const long v = get<long>(object, path, key);
    if (v < 1) fail(path + "." + key, fmt::format("{} is not a positive count", v));
    return v;
  }
};

FrameRange read_range(const ManifestReader& r, const json& j, const std::string& field) {
  if (!j.is_array() || j.size() != 2 || !j[0].is_number_unsigned() || !(j[1].is_null() || j[1].is_number_unsigned()))
    r.fail(field, "must be [START, END] or [START, null] (frames of the file)");
  FrameRange range{j[0].get<std::size_t>(), {}};
  if (!j[1].is_null()) range.end = j[1].get<std::size_t>();
  if (range.end && *range.end <= range.begin) r.fail(field, "needs START < END");
  return range;
}

PhraseSource read_phrase(const ManifestReader& r, const json& j, const std::string& path) {
  PhraseSource p;
  p.file = r.get<std::string>(j, path, "path");
  p.range = read_range(r, r.get<json>(j, path, "range"), path + ".range");
  const json import = r.get<json>(j, path, "import");
  const std::string at = path + ".import";
  p.fps_in = r.get<std::vector<std::string>>(import, at, "fps_in");
  p.units = r.get<std::string>(import, at, "units");
  if (import.contains("joint_map") && !import["joint_map"].is_null())
    p.joint_map = r.get<std::string>(import, at, "joint_map");
  try {  // the options must still mean something (the joint map is read only to replay)
    for (const std::string& f : p.fps_in) parse_fps_override(f);
    metres_per_unit(p.units);
  } catch (const ParameterError& e) {
    r.fail(at, e.what());
  }
  return p;
}

GenerationRecord read_generation(const ManifestReader& r, const json& j, const std::string& path) {
  GenerationRecord g;
  const json model = r.get<json>(j, path, "model");
  g.run = r.get<std::string>(model, path + ".model", "run");
  g.checkpoint = r.get<std::string>(model, path + ".model", "checkpoint");
  g.step = r.get<long>(model, path + ".model", "step");
  g.parameters = r.get<std::string>(model, path + ".model", "parameters");
  g.primed_by = r.get<std::vector<std::string>>(j, path, "primed_by");
  g.prime_frames = r.get<std::size_t>(j, path, "prime_frames");
  Settings& s = g.settings;
  s.frames = r.positive(j, path, "frames");
  s.variations = static_cast<int>(r.positive(j, path, "variations"));
  s.seed = r.get<std::uint64_t>(j, path, "seed");
  const json sampling = r.get<json>(j, path, "sampling");
  s.sampling.temperature = r.get<double>(sampling, path + ".sampling", "temperature");
  s.sampling.sigma_scale = r.get<double>(sampling, path + ".sampling", "sigma_scale");
  s.sampling.most_likely = r.get<bool>(sampling, path + ".sampling", "most_likely");
  // Sessions made before correlated noise sampled independently.
  if (sampling.contains("noise_frames")) s.sampling.noise_frames = r.get<double>(sampling, path + ".sampling", "noise_frames");
  // Sessions made before these sampled with neither.
  if (sampling.contains("component_temperature"))
    s.sampling.component_temperature = r.get<double>(sampling, path + ".sampling", "component_temperature");
  if (sampling.contains("sigma_schedule"))
    for (const auto& [seconds, factor] :
         r.get<std::vector<std::pair<double, double>>>(sampling, path + ".sampling", "sigma_schedule"))
      s.sampling.sigma_schedule.push_back({seconds, factor});
  if (sampling.contains("sigma_repeat")) s.sampling.sigma_repeat = r.get<bool>(sampling, path + ".sampling", "sigma_repeat");
  s.bf16 = r.get<bool>(j, path, "bf16");
  s.hold_bones = j.contains("hold_bones") && r.get<bool>(j, path, "hold_bones");  // sessions before it: off
  s.rigid = j.contains("rigid") && r.get<bool>(j, path, "rigid");
  try {
    s.validate();
  } catch (const ParameterError& e) {
    r.fail(path, e.what());
  }
  const json compute = r.get<json>(j, path, "compute");
  g.threads = static_cast<int>(r.positive(compute, path + ".compute", "threads"));
  g.precision = r.get<std::string>(compute, path + ".compute", "precision");
  g.kernels = r.get<std::string>(compute, path + ".compute", "kernels");
  return g;
}

// A part's clip file: under parts/ of the session (a hand edit must not reach elsewhere), and there.
std::string read_clip_path(const ManifestReader& r, const Session& s, const json& j, const std::string& path) {
  const std::string rel = r.get<std::string>(j, path, "clip");
  const fs::path p(rel);
  const bool inside = p.is_relative() && p.begin() != p.end() && *p.begin() == "parts" &&
                      std::none_of(p.begin(), p.end(), [](const fs::path& e) { return e == ".."; });
  if (!inside || p.extension() != ".json")
    r.fail(path + ".clip", fmt::format("'{}' is not a parts/NAME.json clip", rel));
  if (!fs::exists(s.dir / p)) r.fail(path + ".clip", fmt::format("{} is missing", (s.dir / p).string()));
  return rel;
}

std::vector<Candidate> read_candidates(const ManifestReader& r, const Session& s, const json& j,
                                       const std::string& path) {
  const json list = r.get<json>(j, path, "candidates");
  if (!list.is_array() || list.empty()) r.fail(path + ".candidates", "must list at least one variation");
  std::vector<Candidate> out;
  for (std::size_t k = 0; k < list.size(); ++k) {
    const std::string at = fmt::format("{}.candidates[{}]", path, k);
    Candidate c{read_clip_path(r, s, list[k], at), r.get<int>(list[k], at, "variation"),
                r.get<std::uint64_t>(list[k], at, "sampler_seed")};
    if (c.variation != static_cast<int>(k) + 1)
      r.fail(at + ".variation", fmt::format("is {}; the variations go 1, 2, ... in order", c.variation));
    out.push_back(c);
  }
  return out;
}

// The chosen clip, which must be on the session's skeleton and rate with the frames the manifest says.
Clip load_part_clip(const ManifestReader& r, const Session& s, const Part& p, const std::string& path) {
  Clip clip = load_clip(s.dir / p.chosen_file());
  const std::string field = path + (p.kind == PartKind::Human ? ".clip" : fmt::format(".candidates[{}]", p.chosen - 1));
  if (clip.joints() != s.joints || clip.fps != s.fps)
    r.fail(field, fmt::format("{} has {} joints at {:g} fps; the session's model has {} at {:g}", p.chosen_file(),
                              clip.joints(), clip.fps, s.joints, s.fps));
  if (!s.parts.empty() && !clip.skeleton.same_joints(s.parts.front().chosen_clip.skeleton))
    r.fail(field, fmt::format("{} is not on the skeleton of {}", p.chosen_file(), s.parts.front().chosen_file()));
  if (clip.frames() != p.frames)
    r.fail(path + ".frames", fmt::format("says {}, but {} holds {} frames", p.frames, p.chosen_file(), clip.frames()));
  if (p.kind == PartKind::Human && clip.frames() < kMinPrimeFrames)
    r.fail(path + ".frames", fmt::format("an artist's phrase needs at least {} frames", kMinPrimeFrames));
  return clip;
}

// A model part's primers must be those its mode prescribes, as chosen now.
void check_primers(const ManifestReader& r, const Session& s, const Part& p, const std::string& path) {
  std::vector<std::string> want;
  for (std::size_t i : primer_indices(s.mode, s.parts.size())) want.push_back(s.parts[i].id);
  if (p.generation->primed_by != want)
    r.fail(path + ".provenance.primed_by", fmt::format("is [{}]; in {} mode {} continues [{}]",
                                                       fmt::join(p.generation->primed_by, ", "), to_string(s.mode),
                                                       p.id, fmt::join(want, ", ")));
  if (p.generation->settings.variations != static_cast<int>(p.candidates.size()))
    r.fail(path + ".provenance.variations", fmt::format("is {}, but the part lists {} candidate(s)",
                                                        p.generation->settings.variations, p.candidates.size()));
  if (p.generation->settings.frames != static_cast<long>(p.frames))
    r.fail(path + ".provenance.frames",
           fmt::format("is {}, the part's frames {}", p.generation->settings.frames, p.frames));
}

Part read_part(const ManifestReader& r, const Session& s, const json& j, std::size_t index) {
  const std::string path = fmt::format("parts[{}]", index);
  Part p;
  p.id = r.get<std::string>(j, path, "id");
  if (p.id != part_id(index))
    r.fail(path + ".id", fmt::format("'{}' where {} must come (parts go A1 B1 A2 B2 ...)", p.id, part_id(index)));
  const std::string kind = r.get<std::string>(j, path, "kind");
  const std::string want = index % 2 == 0 ? "human" : "model";
  if (kind != want)
    r.fail(path + ".kind", fmt::format("'{}' where {} must be {} ('human': the artist's A, 'model': the model's B)",
                                       kind, p.id, want));
  p.kind = index % 2 == 0 ? PartKind::Human : PartKind::Model;
  p.frames = static_cast<std::size_t>(r.positive(j, path, "frames"));
  const json provenance = r.get<json>(j, path, "provenance");
  if (p.kind == PartKind::Human) {
    p.clip = read_clip_path(r, s, j, path);
    p.phrase = read_phrase(r, provenance, path + ".provenance");
  } else {
    p.candidates = read_candidates(r, s, j, path);
    p.chosen = r.get<int>(j, path, "chosen");
    if (p.chosen < 1 || p.chosen > static_cast<int>(p.candidates.size()))
      r.fail(path + ".chosen",
             fmt::format("{} is not between 1 and {} (the variations)", p.chosen, p.candidates.size()));
    p.generation = read_generation(r, provenance, path + ".provenance");
    check_primers(r, s, p, path);
  }
  p.chosen_clip = load_part_clip(r, s, p, path);
  return p;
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

void check_model(const Session& s, const Model& model) {
  if (model.fps != s.fps || model.skeleton.size() != s.joints)
    throw InputError(s.manifest().string(), 0, "model.run",
                     fmt::format("{} makes {} joints at {:g} fps; the session holds {} at {:g}", model.run.string(),
                                 model.skeleton.size(), model.fps, s.joints, s.fps));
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

GenerationRecord describe_generation(const Session& s, const Model& model, const Settings& settings,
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
  return g;
}

Clip prime_of(const Session& s, const std::vector<std::size_t>& primers) {
  std::vector<const Clip*> clips;
  for (std::size_t i : primers) clips.push_back(&s.parts[i].chosen_clip);
  return concatenate(clips, "prime");
}

// Runs the generation with the thread count it was made with, then restores ours.
std::vector<Clip> regenerate(const Model& model, const Clip& prime, const GenerationRecord& g) {
  const int ours = omp_get_max_threads();
  omp_set_num_threads(g.threads);
  try {
    std::vector<Clip> clips = continuations(model, prime, g.settings);
    omp_set_num_threads(ours);
    return clips;
  } catch (...) {
    omp_set_num_threads(ours);
    throw;
  }
}

ReplayResult replay_phrase(const Model& model, const Part& p) {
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

ReplayResult replay_generation(const Session& s, const Model& model, const std::string& fingerprint, const Part& p,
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
  const std::vector<Clip> clips = regenerate(model, prime, g);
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
  throw ParameterError(fmt::format("--mode: '{}' is not alternating or reinterpretation", text));
}

std::string to_string(SessionMode mode) {
  return mode == SessionMode::Alternating ? "alternating" : "reinterpretation";
}

std::string part_id(std::size_t index) { return fmt::format("{}{}", index % 2 == 0 ? 'A' : 'B', index / 2 + 1); }

std::string Session::next_id() const { return part_id(parts.size()); }

json session_to_json(const Session& s) {
  json parts = json::array();
  for (const Part& p : s.parts) parts.push_back(part_to_json(p));
  return {{"format", kFormat}, {"version", kVersion},       {"mode", to_string(s.mode)},
          {"model", {{"run", s.run}, {"checkpoint", s.checkpoint}}},
          {"fps", s.fps},      {"joints", s.joints},        {"parts", parts}};
}

Session create_session(const fs::path& dir, const Model& model, SessionMode mode, const PhraseSource& first) {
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

Session load_session(const fs::path& dir) {
  const fs::path file = dir / "session.json";
  const ManifestReader r{file.string()};
  if (!fs::exists(file)) r.fail("", "no session here (chor session new starts one)");
  const json j = read_json_file(file);
  if (!j.is_object()) r.fail("", "is not a JSON object");
  if (r.get<std::string>(j, "", "format") != kFormat) r.fail("format", fmt::format("is not '{}'", kFormat));
  if (const int v = r.get<int>(j, "", "version"); v != kVersion)
    r.fail("version", fmt::format("{} is not {} (the version this chor reads)", v, kVersion));
  Session s;
  s.dir = dir;
  try {
    s.mode = parse_session_mode(r.get<std::string>(j, "", "mode"));
  } catch (const ParameterError&) {
    r.fail("mode", fmt::format("'{}' is not alternating or reinterpretation", j["mode"].get<std::string>()));
  }
  const json model = r.get<json>(j, "", "model");
  s.run = r.get<std::string>(model, "model", "run");
  s.checkpoint = r.get<std::string>(model, "model", "checkpoint");
  if (s.checkpoint != "best" && s.checkpoint != "latest") r.fail("model.checkpoint", "is not best or latest");
  s.fps = r.get<double>(j, "", "fps");
  if (!(s.fps > 0) || !std::isfinite(s.fps)) r.fail("fps", "must be a positive number");
  s.joints = static_cast<std::size_t>(r.positive(j, "", "joints"));
  const json parts = r.get<json>(j, "", "parts");
  if (!parts.is_array() || parts.empty()) r.fail("parts", "must list the parts, A1 first");
  for (std::size_t i = 0; i < parts.size(); ++i) s.parts.push_back(read_part(r, s, parts[i], i));
  return s;
}

Model load_session_model(const Session& s) {
  Model model = load_run(s.run, s.checkpoint);
  check_model(s, model);
  return model;
}

void add_human(Session& s, const Model& model, const PhraseSource& phrase) {
  if (!s.next_is_human())
    throw ParameterError(fmt::format("{}: the model's {} comes next (chor session continue), not the artist's",
                                     s.dir.string(), s.next_id()));
  check_model(s, model);
  append_human(s, read_prime(model, phrase.file, phrase.range, import_options(phrase)), phrase);
}

void continue_model(Session& s, const Model& model, const Settings& asked, const Progress& progress) {
  Settings settings = asked;
  settings.include_prime = false;  // a part holds only its own frames
  settings.validate();
  if (s.next_is_human())
    throw ParameterError(fmt::format("{}: the artist's {} comes next (chor session add), not the model's",
                                     s.dir.string(), s.next_id()));
  check_model(s, model);
  const std::vector<std::size_t> primers = primer_indices(s.mode, s.parts.size());
  const Clip prime = prime_of(s, primers);
  Part p;
  p.id = s.next_id();
  p.kind = PartKind::Model;
  p.frames = static_cast<std::size_t>(settings.frames);
  p.generation = describe_generation(s, model, settings, prime, primers);
  std::vector<Clip> clips = continuations(model, prime, settings, progress);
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
    if (later->generation && std::count(later->generation->primed_by.begin(), later->generation->primed_by.end(), id))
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
  if (s.mode == SessionMode::Alternating) plan.emplace_back("piece", all);
  else {
    plan.emplace_back("human", human);
    if (!model.empty()) plan.emplace_back("model", model);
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

std::vector<ReplayResult> replay_session(const Session& s, const Model& model) {
  check_model(s, model);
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
