// Generation from a request: the phrase it primes with (a file or a corpus's
// clip, its frames, rate and BVH length unit), the sampling settings (the
// verbs' defaults), and the generate job. Sessions read their phrases and
// settings here too.
#include "serve/generation.hpp"

#include <fmt/format.h>

#include "generate/osc_sender.hpp"
#include "motion/clip.hpp"
#include "serve/fields.hpp"
#include "serve/views.hpp"

namespace chor::serve {

namespace fs = std::filesystem;
using nlohmann::json;

// {path, [clip], [begin], [end], [fps], [units]}; a session's phrase is a file
// only. `name` is the body's field (prime, leader, start) the errors name.
Prime PrimeReader::read_spec(const json& spec, bool file_only, const char* name) const {
  if (!spec.is_object()) throw HttpError(400, fmt::format("{}: must be an object {{path, begin, end}}", name));
  Prime p;
  p.field = name;
  p.file = data_.resolve(string_field(spec, "path"));
  if (fs::is_directory(p.file)) p.file /= "corpus.json";
  if (field(spec, "clip") || p.file.filename() == "corpus.json") {
    if (file_only) throw HttpError(400, "prime: a session's phrase must be a file (BVH, CSV or clip), not a corpus's clip");
    p.corpus_clip = static_cast<std::size_t>(int_field(spec, "clip", 0, 0, 1000000));
  }
  const long max = static_cast<long>(limits_.max_clip_frames);
  p.range.begin = static_cast<std::size_t>(int_field(spec, "begin", 0, 0, max));
  if (field(spec, "end")) p.range.end = static_cast<std::size_t>(int_field(spec, "end", {}, 1, max));
  if (p.range.end && *p.range.end <= p.range.begin)
    throw HttpError(400, fmt::format("{}: end {} must be after begin {}", name, *p.range.end, p.range.begin));
  if (field(spec, "fps")) p.fps_in.push_back(fmt::format("{}", int_field(spec, "fps", {}, 1, 1000)));
  p.units = units_field(spec, generate::PhraseSource{}.units);  // the library's default BVH unit unless asked
  return p;
}

Clip PrimeReader::read_clip(const Prime& p) const {
  const model::Model& model = need_model(model_);
  const ImportOptions options = generate::import_options(p.source());
  if (!p.corpus_clip) return generate::read_prime(model, p.file, p.range, options);
  const Clip clip = read_viewed(p.file, p.corpus_clip, options, limits_.max_clip_frames);
  const std::size_t end = p.range.end.value_or(clip.frames());
  if (p.range.begin >= end || end > clip.frames())
    throw HttpError(400, fmt::format("{}: frames {}-{} are not within the clip's {} frames", p.field, p.range.begin,
                                     end, clip.frames()));
  return generate::conform_prime(model, slice_frames(clip, p.range.begin, end), options);
}

const model::Model& need_model(const std::optional<model::Model>& model) {
  if (!model) throw HttpError(409, "the studio was started without a model (chor studio --model RUN)");
  return *model;
}

// A bad target is a 400 naming the field (OscSender's ParameterError), before any job starts.
OscPlayback read_osc(const json& body) {
  if (!field(body, "osc")) return {};
  return {std::make_shared<generate::OscSender>(string_field(body, "osc"), "osc")};
}

JobProgress OscPlayback::generating(const JobProgress& progress) const {
  if (!sender) return progress;
  return [progress](long done, long total) { progress(done, 2 * total); };
}

void OscPlayback::play(const Clip& clip, double fps, const JobProgress& progress) const {
  if (!sender) return;
  generate::play_over_osc(*sender, {clip}, fps, [&](long done, long total) { progress(total + done, 2 * total); });
}

generate::Settings read_settings(const json& body, const Limits& l) {
  generate::Settings s;
  s.sampling = generate::verb_sampling();  // the verbs' defaults: correlated draws, breathing widths
  s.frames = int_field(body, "frames", 150, 1, l.max_frames);
  s.variations = static_cast<int>(int_field(body, "variations", 3, 1, l.max_variations));
  s.seed = static_cast<std::uint64_t>(int_field(body, "seed", 1, 0, 1L << 53));
  s.sampling.temperature = number_field(body, "temperature", 1, 0.01, 10);
  s.sampling.sigma_scale = number_field(body, "sigma_scale", 1, 0, 10);
  s.sampling.most_likely = bool_field(body, "most_likely", false);
  s.sampling.noise_frames = number_field(body, "noise_frames", s.sampling.noise_frames, 0, 1000);
  s.sampling.blend_frames = number_field(body, "blend_frames", s.sampling.blend_frames, 0, 1000);
  s.sampling.component_temperature = number_field(body, "component_temperature", 1, 0.05, 20);
  if (const json* schedule = field(body, "sigma_schedule"); schedule && !schedule->is_null()) {
    if (!schedule->is_string())
      throw HttpError(400, fmt::format("sigma_schedule: {} is not a string like \"0:1,60:1.1\"",
                                       schedule->dump().substr(0, 40)));
    const generate::SigmaSchedule asked = generate::parse_sigma_schedule(schedule->get<std::string>(), "sigma_schedule");
    s.sampling.sigma_schedule = asked.keys;
    s.sampling.sigma_repeat = asked.repeat;
  }
  s.rigid = bool_field(body, "rigid", generate::kDefaultRigid);
  s.plant_feet = bool_field(body, "plant_feet", generate::kDefaultPlantFeet);
  s.hold_hands = bool_field(body, "hold_hands", generate::kDefaultHoldHands);
  // A partner's reach (generate::Settings::reach); absent or null: the model's.
  if (const json* reach = field(body, "reach_m"); reach && !reach->is_null())
    s.reach = number_field(body, "reach_m", 0, 0, 100);
  s.validate();
  return s;
}

void GenerationHandlers::add_routes(RouteTable& table) {
  // {prime | leader, frames, variations, ...}: a job
  table.add("POST", "/api/generate", member_handler(*this, &GenerationHandlers::post_generate));
}

Response GenerationHandlers::post_generate(const Request& r, const Captures&) {
  const json body = parse_body(r.body);
  check_generation_kind(body);
  const generate::Settings settings = read_settings(body, limits_);
  const OscPlayback osc = read_osc(body);
  if (model_->partner) return generate_partners(body, settings, osc);
  const json* spec = field(body, "prime");
  if (!spec) throw HttpError(400, "prime: missing ({path, begin, end})");
  const Prime prime = primes_.read_spec(*spec, false);
  Clip prime_clip = primes_.read_clip(prime);  // here, so that a bad prime is a 400 now, not a failed job
  return submitted(jobs_.submit("generate", [this, settings, osc,
                                             prime = std::move(prime_clip)](const JobProgress& progress) {
    const std::vector<Clip> clips = generate::continuations(*model_, prime, settings, osc.generating(progress));
    osc.play(clips.front(), model_->fps, progress);
    return json{{"kind", "solo"},
                {"prime", clip_view(prime)},
                {"variations", variations_view(clips, settings.seed)},
                {"frames", settings.frames},
                {"seed", settings.seed},
                {"sampling", generate::sampling_to_json(settings.sampling)}};
  }));
}

}  // namespace chor::serve
