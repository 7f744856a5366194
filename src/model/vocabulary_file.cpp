#include "model/vocabulary_file.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "common/atomic_file.hpp"
#include "common/errors.hpp"
#include "common/npy.hpp"
#include "common/json_field.hpp"
#include "motion/clip_store.hpp"

namespace chor::model {

using nlohmann::json;

const Symbol* Vocabulary::find(const std::string& name) const {
  for (const Symbol& s : symbols)
    if (s.name == name) return &s;
  return nullptr;
}

std::size_t Vocabulary::nearest(const float* z, double& distance, double& second) const {
  std::size_t best = 0;
  distance = second = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < symbols.size(); ++k) {
    double d2 = 0;
    for (int j = 0; j < latent; ++j) {
      const double d = z[j] - symbols[k].centroid[j];
      d2 += d * d;
    }
    const double d = std::sqrt(d2);
    if (d < distance) second = distance, distance = d, best = k;
    else if (d < second) second = d;
  }
  return best;
}

json to_json(const Vocabulary& v) {
  json symbols = json::array();
  for (const Symbol& s : v.symbols)
    symbols.push_back({{"name", s.name},
                       {"centroid", s.centroid},
                       {"count", s.count},
                       {"frequency", v.phrases > 0 ? static_cast<double>(s.count) / v.phrases : 0.0},
                       {"spread", s.spread},
                       {"prototype", {{"clip", s.prototype.clip}, {"start", s.prototype.start}}}});
  return {{"format", "chor.vocabulary"}, {"version", 1},          {"fps", v.fps},       {"phrase_frames", v.phrase_frames},
          {"latent", v.latent},          {"phrases", v.phrases}, {"symbols", symbols}};
}

namespace {

constexpr const char* kPrototypes = "vocabulary.npy";

// The symbols' prototype phrases from `file` (its shape checked against the vocabulary's).
void read_prototypes(const std::filesystem::path& file, Vocabulary& v) {
  const NpyArray<float> a = load_npy_f32(file);
  const std::size_t P = static_cast<std::size_t>(v.phrase_frames);
  if (a.shape.size() != 4 || a.shape[0] != v.symbols.size() || a.shape[1] != P || a.shape[3] != 3 || a.shape[2] == 0)
    throw InputError(file.string(), 0, "shape",
                     fmt::format("must be [{} symbols, {} frames, joints, 3]", v.symbols.size(), P));
  v.joints = static_cast<int>(a.shape[2]);
  const std::size_t each = P * a.shape[2] * 3;
  for (std::size_t k = 0; k < v.symbols.size(); ++k) {
    const auto begin = a.data.begin() + static_cast<std::ptrdiff_t>(k * each);
    v.symbols[k].phrase.assign(begin, begin + static_cast<std::ptrdiff_t>(each));
    for (float x : v.symbols[k].phrase)
      if (!std::isfinite(x)) throw InputError(file.string(), 0, v.symbols[k].name, "holds a value that is not finite");
  }
}

}  // namespace

Vocabulary vocabulary_file_from_json(const json& j, const std::string& file) {
  if (json_field<std::string>(j, "format", file) != "chor.vocabulary")
    throw InputError(file, 0, "format", "is not chor.vocabulary");
  Vocabulary v;
  v.fps = json_field<double>(j, "fps", file);
  v.phrase_frames = json_field<int>(j, "phrase_frames", file);
  v.latent = json_field<int>(j, "latent", file);
  v.phrases = json_field<long>(j, "phrases", file);
  if (!(v.fps > 0) || v.phrase_frames < 2 || v.latent < 1)
    throw InputError(file, 0, "fps", "fps, phrase_frames and latent must be positive (phrases of 2 frames or more)");
  const json symbols = json_field<json>(j, "symbols", file);
  if (!symbols.is_array() || symbols.empty()) throw InputError(file, 0, "symbols", "must be a list of one or more");
  for (const json& s : symbols) {
    Symbol out;
    out.name = json_field<std::string>(s, "name", file);
    out.centroid = json_field<std::vector<float>>(s, "centroid", file);
    if (out.centroid.size() != static_cast<std::size_t>(v.latent))
      throw InputError(file, 0, "symbols.centroid", fmt::format("{}: {} values, not latent's {}", out.name,
                                                                  out.centroid.size(), v.latent));
    for (float c : out.centroid)
      if (!std::isfinite(c)) throw InputError(file, 0, "symbols.centroid", fmt::format("{}: not finite", out.name));
    out.count = json_field<long>(s, "count", file);
    out.spread = json_field<double>(s, "spread", file);
    const json prototype = json_field<json>(s, "prototype", file);
    out.prototype = {json_field<std::string>(prototype, "clip", file), json_field<long>(prototype, "start", file)};
    if (v.find(out.name)) throw InputError(file, 0, "symbols.name", fmt::format("{} twice", out.name));
    v.symbols.push_back(std::move(out));
  }
  return v;
}

Vocabulary load_vocabulary(const std::filesystem::path& run) {
  const std::filesystem::path file = run / "vocabulary.json";
  if (!std::filesystem::exists(file))
    throw InputError(file.string(), 0, "", "missing: not a vocabulary run (chor train --vocabulary)");
  const json j = read_json_file(file);
  Vocabulary v = vocabulary_file_from_json(j, file.string());
  if (j.contains("prototypes")) {
    const std::string name = json_field<std::string>(j, "prototypes", file.string());
    if (name != kPrototypes) throw InputError(file.string(), 0, "prototypes", fmt::format("must be {}", kPrototypes));
    read_prototypes(run / name, v);
  }
  return v;
}

Clip prototype_clip(const Vocabulary& v, std::size_t k, const Skeleton& skeleton) {
  Clip clip;
  clip.name = v.symbols[k].name;
  clip.skeleton = skeleton;
  clip.fps = v.fps;
  clip.positions = v.symbols[k].phrase;
  return clip;
}

void save_vocabulary(const std::filesystem::path& run, const Vocabulary& v) {
  json j = to_json(v);
  const std::size_t each = static_cast<std::size_t>(v.phrase_frames) * v.joints * 3;
  const bool prototypes = v.joints > 0 && std::all_of(v.symbols.begin(), v.symbols.end(), [&](const Symbol& s) {
    return s.phrase.size() == each;
  });
  if (prototypes) {
    std::vector<float> all;
    all.reserve(each * v.symbols.size());
    for (const Symbol& s : v.symbols) all.insert(all.end(), s.phrase.begin(), s.phrase.end());
    const std::vector<std::size_t> shape{v.symbols.size(), static_cast<std::size_t>(v.phrase_frames),
                                         static_cast<std::size_t>(v.joints), 3};
    write_file_atomic(run / kPrototypes, encode_npy(shape, all.data()));
    j["prototypes"] = kPrototypes;
  }
  write_file_atomic(run / "vocabulary.json", j.dump(1) + "\n");
}

}  // namespace chor::model
