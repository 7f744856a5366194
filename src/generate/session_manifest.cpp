// session.json: a Session to JSON and back. Reading checks everything a hand
// edit could break, naming the field by its path (parts[2].chosen).
#include "generate/session.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "common/errors.hpp"
#include "common/json_field.hpp"
#include "common/json_reader.hpp"
#include "motion/bvh.hpp"
#include "motion/clip_store.hpp"

namespace chor::generate {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr const char* kFormat = "chor.session";
constexpr int kVersion = 1;

// ------------------------------------------------------------------ JSON out

json range_to_json(const FrameRange& r) { return {r.begin, r.end ? json(*r.end) : json(nullptr)}; }

json phrase_to_json(const PhraseSource& p) {
  return {{"path", p.file.string()},
          {"range", range_to_json(p.range)},
          {"import",
           {{"fps_in", p.fps_in},
            {"units", p.units},
            {"joint_map", p.joint_map.empty() ? json(nullptr) : json(p.joint_map.string())},
            {"keep_height", p.keep_height}}}};
}

json generation_to_json(const GenerationRecord& g) {
  json j = {{"model", {{"run", g.run}, {"checkpoint", g.checkpoint}, {"step", g.step}, {"parameters", g.parameters}}},
            {"primed_by", g.primed_by},
            {"prime_frames", g.prime_frames},
            {"compute", {{"threads", g.threads}, {"precision", g.precision}, {"kernels", g.kernels}}}};
  j.update(to_json(g.settings));  // frames, variations, seed, sampling, ... (settings.hpp)
  return j;
}

json generation_json(const GenerationRecord& g) {
  json j = generation_to_json(g);
  if (g.partner_start) j["partner_start"] = {{"from", g.partner_start->from}, {"frames", g.partner_start->frames}};
  return j;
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
  j["provenance"] = generation_json(*p.generation);
  return j;
}

// ------------------------------------------------------------------- JSON in

// session.json's fields, each named by its path (parts[2].chosen) in errors.
using ManifestReader = JsonPathReader;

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
  // Sessions from before recordings stood on the floor (issue 29) read their phrases at the files' heights.
  p.keep_height = import.contains("keep_height") ? r.get<bool>(import, at, "keep_height") : true;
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
  g.settings = settings_from_json(j, r.file, path);
  if (j.contains("partner_start")) {
    const json start = r.get<json>(j, path, "partner_start");
    g.partner_start = PartnerStart{r.get<std::string>(start, path + ".partner_start", "from"),
                                   r.get<std::size_t>(start, path + ".partner_start", "frames")};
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

// A duet's partner starts as duet_start says from the parts before it; other modes' parts have no partner.
void check_partner_start(const ManifestReader& r, const Session& s, const GenerationRecord& g,
                         const std::string& field) {
  if (s.mode != SessionMode::Duet) {
    if (g.partner_start) r.fail(field, fmt::format("only a duet's parts have one; this session is {}", to_string(s.mode)));
    return;
  }
  if (!g.partner_start) r.fail(field, "missing (a duet's partner records where it started)");
  const Part& leader = s.parts.back();
  if (g.settings.frames != static_cast<long>(leader.frames))
    r.fail(field.substr(0, field.rfind('.')) + ".frames",
           fmt::format("is {}; a duet's partner dances {}'s {} frames", g.settings.frames, leader.id, leader.frames));
  PartnerStart want;
  try {
    want = duet_start(s, s.parts.size());
  } catch (const ParameterError& e) {
    r.fail(field, e.what());
  }
  if (*g.partner_start != want)
    r.fail(field, fmt::format("is {{from {}, {} frames}}; {} starts from {}, {} frames", g.partner_start->from,
                              g.partner_start->frames, part_id(s.parts.size()), want.from, want.frames));
}

// A model part's primers must be those its mode prescribes, as chosen now.
void check_primers(const ManifestReader& r, const Session& s, const Part& p, const std::string& path) {
  std::vector<std::string> want;
  for (std::size_t i : primer_indices(s.mode, s.parts.size())) want.push_back(s.parts[i].id);
  if (p.generation->primed_by != want)
    r.fail(path + ".provenance.primed_by", fmt::format("is [{}]; in {} mode {} continues [{}]",
                                                       fmt::join(p.generation->primed_by, ", "), to_string(s.mode),
                                                       p.id, fmt::join(want, ", ")));
  check_partner_start(r, s, *p.generation, path + ".provenance.partner_start");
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

}  // namespace

json session_to_json(const Session& s) {
  json parts = json::array();
  for (const Part& p : s.parts) parts.push_back(part_to_json(p));
  return {{"format", kFormat}, {"version", kVersion},       {"mode", to_string(s.mode)},
          {"model", {{"run", s.run}, {"checkpoint", s.checkpoint}}},
          {"fps", s.fps},      {"joints", s.joints},        {"parts", parts}};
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
    r.fail("mode", fmt::format("'{}' is not alternating, reinterpretation or duet", j["mode"].get<std::string>()));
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

}  // namespace chor::generate
