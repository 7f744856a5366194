#include "model/vocabulary_file.hpp"

#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "common/errors.hpp"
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
  return vocabulary_file_from_json(read_json_file(file), file.string());
}

}  // namespace chor::model
