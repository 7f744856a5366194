#include "generate/compose.hpp"

#include <cmath>
#include <filesystem>
#include <sstream>

#include <fmt/format.h>

#include "common/atomic_file.hpp"
#include "common/errors.hpp"
#include "common/json_field.hpp"
#include "common/text.hpp"

namespace chor::generate {

namespace fs = std::filesystem;
using nlohmann::json;

Score score_from_text(const std::string& text, const std::string& where) {
  Score score;
  std::string word;
  std::istringstream in(text);
  while (in >> word) {
    for (const std::string& name : split(word, ','))
      if (!name.empty()) score.phrases.push_back({.start = 0, .symbol = name, .z = {}, .distance = 0, .confidence = 0});
  }
  if (score.phrases.empty()) throw InputError(where, 0, "", "names no symbol: a score is symbols, as \"M12 M03 M07\"");
  return score;
}

Score score_from_json(const json& j, const std::string& file) {
  if (!j.is_object() || json_field<std::string>(j, "format", file) != "chor.score")
    throw InputError(file, 0, "format", "is not chor.score");
  Score score;
  if (j.contains("fps")) score.fps = json_field<double>(j, "fps", file);
  if (j.contains("phrase_frames")) score.phrase_frames = json_field<int>(j, "phrase_frames", file);
  if (j.contains("model")) score.model = json_field<std::string>(j, "model", file);
  const json phrases = json_field<json>(j, "phrases", file);
  if (!phrases.is_array() || phrases.empty()) throw InputError(file, 0, "phrases", "must be a list of one or more");
  for (std::size_t i = 0; i < phrases.size(); ++i) {
    const json& p = phrases[i];
    const std::string field = fmt::format("phrases[{}]", i);
    if (!p.is_object()) throw InputError(file, 0, field, "must be an object with a symbol");
    ScorePhrase out;
    out.symbol = json_field<std::string>(p, "symbol", file);
    if (p.contains("start")) out.start = json_field<long>(p, "start", file);
    if (p.contains("z")) out.z = json_field<std::vector<float>>(p, "z", file);
    for (float z : out.z)
      if (!std::isfinite(z)) throw InputError(file, 0, field + ".z", "holds a value that is not finite");
    score.phrases.push_back(std::move(out));
  }
  return score;
}

Score read_score(const std::string& file_or_text) {
  std::error_code ec;
  if (!fs::is_regular_file(file_or_text, ec)) return score_from_text(file_or_text, "score");
  const std::string bytes = read_file(file_or_text);
  const json j = json::parse(bytes, nullptr, false);
  if (j.is_object()) return score_from_json(j, file_or_text);
  if (!j.is_discarded() || bytes.find('{') != std::string::npos)
    throw InputError(file_or_text, 0, "", "is neither chor.score JSON nor a score of symbols (\"M12 M03 M07\")");
  return score_from_text(bytes, file_or_text);
}

ScoreCodes score_codes(const Score& score, const model::Vocabulary& v, const ComposeOptions& options,
                       const std::string& where) {
  if (score.phrase_frames != 0 && score.phrase_frames != v.phrase_frames)
    throw InputError(where, 0, "phrase_frames",
                     fmt::format("{}: the vocabulary's phrases are {} frames", score.phrase_frames, v.phrase_frames));
  if (score.fps != 0 && std::abs(score.fps - v.fps) > 1e-6)
    throw InputError(where, 0, "fps", fmt::format("{:g}: the vocabulary's rate is {:g} fps", score.fps, v.fps));
  const double join = options.join_seconds * v.fps;
  if (!(join >= 0) || join > v.phrase_frames)
    throw ParameterError(fmt::format("--join {:g}: must be 0 to a phrase ({:g} s)", options.join_seconds,
                                     v.phrase_frames / v.fps));
  ScoreCodes codes{v.latent, v.phrase_frames, static_cast<int>(std::lround(join)), {}};
  for (std::size_t i = 0; i < score.phrases.size(); ++i) {
    const ScorePhrase& p = score.phrases[i];
    const model::Symbol* symbol = v.find(p.symbol);
    if (!symbol)
      throw InputError(where, 0, fmt::format("phrases[{}].symbol", i),
                       fmt::format("{}: the vocabulary has no such symbol (it has {} to {}; chor vocab lists them)",
                                   p.symbol, v.symbols.front().name, v.symbols.back().name));
    if (!p.z.empty() && p.z.size() != static_cast<std::size_t>(v.latent))
      throw InputError(where, 0, fmt::format("phrases[{}].z", i),
                       fmt::format("{} values: the vocabulary's codes have {}", p.z.size(), v.latent));
    const std::vector<float>& z = p.z.empty() || options.from_symbols ? symbol->centroid : p.z;
    codes.z.insert(codes.z.end(), z.begin(), z.end());
  }
  return codes;
}

Clip composition_start(const model::Model& model, const model::Vocabulary& v, const Score& score) {
  const model::Symbol* first = score.phrases.empty() ? nullptr : v.find(score.phrases.front().symbol);
  const std::string file = (model.run / "vocabulary.json").string();
  if (!first) throw InputError(file, 0, "symbols", "the score's first symbol is not the vocabulary's");
  if (first->phrase.empty() || v.joints != static_cast<int>(model.skeleton.size()))
    throw InputError(file, 0, "prototypes",
                     "the vocabulary holds no prototype phrases on the model's skeleton (a run before them): give "
                     "--prime FILE to start from");
  const Clip phrase = model::prototype_clip(v, static_cast<std::size_t>(first - v.symbols.data()), model.skeleton);
  Clip start = slice_frames(phrase, 0, 1);
  start.source = {file, "prototype", model.fps, 0};
  return start;
}

std::vector<Clip> compose(const model::Model& model, const ScoreCodes& codes, const Clip& start,
                          const Settings& settings, const std::string& name, const Progress& progress) {
  settings.validate();
  require_vocabulary(model, "compose");
  // The decoder starts from rest on the start's last frame, as it learnt from its windows.
  const Clip context = slice_frames(start, start.frames() - 1, start.frames());
  Generator generator(model, context, settings, nullptr, &codes);
  const long frames = static_cast<long>(codes.phrases()) * codes.phrase_frames;
  std::vector<Clip> clips = generated_clips(model, name, settings.variations, nullptr, static_cast<std::size_t>(frames));
  generate_into(generator, frames, clips, progress);
  return clips;
}

}  // namespace chor::generate
