#include "generate/notation.hpp"

#include <cmath>

#include <fmt/format.h>

#include "common/errors.hpp"
#include "motion/coordinates.hpp"
#include "motion/floor.hpp"
#include "nn/vae.hpp"

namespace chor::generate {

using nlohmann::json;

json to_json(const Score& s) {
  json phrases = json::array();
  for (const ScorePhrase& p : s.phrases)
    phrases.push_back({{"start", p.start}, {"symbol", p.symbol}, {"z", p.z}, {"distance", p.distance},
                       {"confidence", p.confidence}});
  return {{"format", "chor.score"}, {"fps", s.fps}, {"phrase_frames", s.phrase_frames}, {"model", s.model},
          {"phrases", phrases}};
}

std::string score_text(const Score& s) {
  std::string out;
  for (const ScorePhrase& p : s.phrases)
    out += fmt::format("{:8.2f} s  {:<6} {:.2f}\n", static_cast<double>(p.start) / s.fps, p.symbol, p.confidence);
  return out;
}

namespace {

// The recording's frames as the vocabulary's network read its training frames: encoded, normalized.
std::vector<float> network_frames(const model::Model& model, const Clip& recording) {
  const FrameCodec codec(model.coords, model.skeleton, (model.run / "config.json").string());
  Clip floored = recording;  // stood on its floor, as the corpus's clips were
  stand_on_floor(floored);
  std::vector<float> x = codec.encode_clip(floored);
  const std::size_t c = static_cast<std::size_t>(codec.width());
  for (std::size_t i = 0; i < x.size(); ++i) x[i] = (x[i] - model.normalization.mean[i % c]) / model.normalization.std[i % c];
  return x;
}

}  // namespace

void require_vocabulary(const model::Model& model, const std::string& verb) {
  if (!model.vocabulary)
    throw ParameterError(fmt::format("--model {}: is a {} model; {} takes a movement vocabulary (chor train "
                                     "--vocabulary), and chor generate {} dances this one",
                                     model.run.string(), model.partner ? "partner" : "solo", verb,
                                     model.partner ? "--partner-of" : "--prime"));
}

Score notate(const model::Model& model, const model::Vocabulary& vocabulary, const Clip& recording) {
  require_vocabulary(model, "notate");
  const model::VocabularyShape& shape = *model.vocabulary;
  const std::size_t P = static_cast<std::size_t>(shape.phrase_frames);
  if (recording.frames() < P)
    throw InputError(recording.source.path.empty() ? recording.name : recording.source.path, 0, "frames",
                     fmt::format("{} frames ({:.2f} s) is shorter than one phrase: {} frames at {:g} fps",
                                 recording.frames(), recording.seconds(), P, model.fps));
  nn::ModelConfig frame = model.network.layout.config;
  frame.condition = 0;
  const nn::VaeLayout layout = nn::make_vae_layout(model::vae_config(frame, shape));
  const std::vector<float> x = network_frames(model, recording);
  const std::size_t c = static_cast<std::size_t>(frame.input), Z = static_cast<std::size_t>(shape.latent);
  std::vector<const float*> phrases;
  for (std::size_t t = 0; t + P <= recording.frames(); t += P) phrases.push_back(x.data() + t * c);
  const std::vector<float> codes = nn::vae_phrase_codes(layout, model.network.params.data(), phrases, 64);
  Score score{model.fps, shape.phrase_frames, model.run.string(), {}};
  for (std::size_t i = 0; i < phrases.size(); ++i) {
    ScorePhrase p;
    p.start = static_cast<long>(i * P);
    p.z.assign(codes.begin() + static_cast<std::ptrdiff_t>(i * Z), codes.begin() + static_cast<std::ptrdiff_t>((i + 1) * Z));
    double second = 0;
    p.symbol = vocabulary.symbols[vocabulary.nearest(p.z.data(), p.distance, second)].name;
    p.confidence = std::isfinite(second) && second > 0 ? 1 - p.distance / second : 1;
    score.phrases.push_back(std::move(p));
  }
  return score;
}

}  // namespace chor::generate
