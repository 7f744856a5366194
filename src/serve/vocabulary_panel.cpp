#include "serve/vocabulary_panel.hpp"

#include <fmt/format.h>

#include "generate/compose.hpp"
#include "generate/notation.hpp"
#include "render/video.hpp"
#include "serve/fields.hpp"
#include "serve/views.hpp"

namespace chor::serve {

using nlohmann::json;

StudioVocabulary load_studio_vocabulary(const std::filesystem::path& run, const std::string& checkpoint) {
  StudioVocabulary v;
  if (run.empty()) return v;
  v.model = model::load_run(run, checkpoint);
  generate::require_vocabulary(*v.model, "studio --vocabulary");
  v.symbols = model::load_vocabulary(run);
  return v;
}

void VocabularyHandlers::add_routes(RouteTable& table) {
  table.add("GET", "/api/vocabulary", member_handler(*this, &VocabularyHandlers::get_vocabulary));
  table.add("POST", "/api/notate", member_handler(*this, &VocabularyHandlers::post_notate));
  table.add("POST", "/api/compose", member_handler(*this, &VocabularyHandlers::post_compose));
}

const StudioVocabulary& VocabularyHandlers::need() const {
  if (!vocabulary_.model) throw HttpError(409, "the studio has no vocabulary: start it with --vocabulary RUN");
  return vocabulary_;
}

namespace {

json palette_poses(const model::Symbol& s, std::size_t values, std::size_t frames) {
  json poses = json::array();
  if (s.phrase.empty()) return poses;
  for (std::size_t t : render::sheet_frames(frames, kPalettePoses)) {
    const auto begin = s.phrase.begin() + static_cast<std::ptrdiff_t>(t * values);
    poses.push_back(positions_json(std::vector<float>(begin, begin + static_cast<std::ptrdiff_t>(values))));
  }
  return poses;
}

// The body's score: text ("M01 M03"), a list of names, or a chor.score object.
generate::Score score_of(const json& body) {
  const json* score = field(body, "score");
  if (!score) throw HttpError(400, "score: missing (symbols as \"M01 M03\", a list of them, or a chor.score)");
  if (score->is_string()) return generate::score_from_text(score->get<std::string>(), "score");
  if (score->is_object()) return generate::score_from_json(*score, "score");
  if (!score->is_array()) throw HttpError(400, "score: must be text, a list of symbols or a chor.score object");
  std::string text;
  for (const json& s : *score) {
    if (!s.is_string()) throw HttpError(400, "score: each symbol is a name, as \"M01\"");
    text += s.get<std::string>() + " ";
  }
  return generate::score_from_text(text, "score");
}

}  // namespace

Response VocabularyHandlers::get_vocabulary(const Request&, const Captures&) const {
  const StudioVocabulary& v = need();
  const model::Vocabulary& s = v.symbols;
  json symbols = json::array();
  for (const model::Symbol& sym : s.symbols)
    symbols.push_back({{"name", sym.name},
                       {"count", sym.count},
                       {"frequency", s.phrases > 0 ? static_cast<double>(sym.count) / s.phrases : 0.0},
                       {"spread", sym.spread},
                       {"poses", palette_poses(sym, v.model->skeleton.size() * 3, static_cast<std::size_t>(s.phrase_frames))}});
  return json_response({{"model", v.model->run.string()},
                        {"fps", s.fps},
                        {"phrase_frames", s.phrase_frames},
                        {"latent", s.latent},
                        {"parents", v.model->skeleton.parents},
                        {"symbols", symbols}});
}

Response VocabularyHandlers::post_notate(const Request& r, const Captures&) const {
  const StudioVocabulary& v = need();
  const json body = parse_body(r.body);
  const json* spec = field(body, "recording");
  if (!spec) throw HttpError(400, "recording: missing ({path, [clip], [begin], [end], [fps], [units]})");
  const Clip recording = primes_.read_clip(primes_.read_spec(*spec, false, "recording"));
  return json_response(generate::to_json(generate::notate(*v.model, v.symbols, recording)));
}

Response VocabularyHandlers::post_compose(const Request& r, const Captures&) {
  const StudioVocabulary& v = need();
  const json body = parse_body(r.body);
  generate::Settings settings = read_settings(body, limits_);
  const generate::Score score = score_of(body);
  if (score.phrases.size() > kMaxScorePhrases)
    throw HttpError(400, fmt::format("score: {} phrases; at most {}", score.phrases.size(), kMaxScorePhrases));
  const std::string from = field(body, "from") ? string_field(body, "from") : "codes";
  if (from != "codes" && from != "symbols") throw HttpError(400, "from: must be codes or symbols");
  const generate::ComposeOptions options{from == "symbols", number_field(body, "join_seconds", 0.2, 0, 10)};
  generate::ScoreCodes codes = generate::score_codes(score, v.symbols, options, "score");  // a 400 now, not a failed job
  const json* prime = field(body, "prime");
  Clip start = prime ? primes_.read_clip(primes_.read_spec(*prime, false))
                     : generate::composition_start(*v.model, v.symbols, score);
  json symbols = json::array();
  for (const generate::ScorePhrase& p : score.phrases) symbols.push_back(p.symbol);
  return submitted(jobs_.submit("compose", [this, settings, codes = std::move(codes), start = std::move(start),
                                            symbols, continues = prime != nullptr](const JobProgress& progress) {
    const std::vector<Clip> clips = generate::compose(*vocabulary_.model, codes, start, settings, "composition", progress);
    json result = {{"kind", "composition"},
                   {"symbols", symbols},
                   {"phrase_frames", codes.phrase_frames},
                   {"variations", variations_view(clips, settings.seed)},
                   {"seed", settings.seed}};
    if (continues) result["prime"] = clip_view(start);  // the phrase it continues, as a generation's
    return result;
  }));
}

}  // namespace chor::serve
