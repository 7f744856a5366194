// A partner model's generation in the studio (issue 16), as chor generate
// --partner-of does it (cmd_generate.cpp): the artist's phrase is the leader,
// observed and never generated; each variation is a follower as long as it,
// in its world frame, starting from the leader's first second turned to face
// it a metre away (or from the request's own start).
#include <fmt/format.h>

#include "generate/partner.hpp"
#include "serve/fields.hpp"
#include "serve/generation.hpp"
#include "serve/views.hpp"

namespace chor::serve {

using nlohmann::json;

// --prime's and --partner-of's refusals, by the body's fields: a solo model
// continues a `prime`, a partner model dances with a `leader`.
void GenerationHandlers::check_generation_kind(const json& body) const {
  const model::Model& model = need_model(model_);
  const std::string run = model.run.filename().string();
  if (model.partner && field(body, "prime"))
    throw HttpError(400, fmt::format("prime: {} is a partner model: it dances with a leader; send the phrase as "
                                     "leader ({{path, begin, end}})",
                                     run));
  if (!model.partner && field(body, "leader"))
    throw HttpError(400, fmt::format("leader: {} is a solo model: it continues a phrase; send it as prime (a partner "
                                     "model is trained with chor train --partner)",
                                     run));
  if (!model.partner && field(body, "start"))
    throw HttpError(400, "start: the partner's first frames, for a partner model beside leader");
  if (model.partner && !field(body, "leader"))
    throw HttpError(400, fmt::format("leader: missing ({{path, begin, end}}): {} is a partner model", run));
}

// The leader as a prime is read (so an unmappable skeleton gets chor import's
// error), at most a job's frames at the model's rate.
Clip GenerationHandlers::read_leader(const Prime& prime) const {
  Clip leader = primes_.read_clip(prime);
  if (leader.frames() > static_cast<std::size_t>(limits_.max_frames))
    throw HttpError(400, fmt::format("leader: {} frames at the model's {:g} fps is more than a job dances (at most {})",
                                     leader.frames(), model_->fps, limits_.max_frames));
  return leader;
}

// The body's `start` (a phrase, as the leader is named), or the leader's first second turned to face it.
Clip GenerationHandlers::read_partner_start(const json& body, const Clip& leader) const {
  const json* spec = field(body, "start");
  if (!spec)
    return generate::facing_start(leader, static_cast<std::size_t>(generate::kPartnerStartSeconds * model_->fps));
  Clip start = primes_.read_clip(primes_.read_spec(*spec, false, "start"));
  if (start.frames() >= leader.frames())
    throw HttpError(400, fmt::format("start: its {} frames are not shorter than the leader's {}", start.frames(),
                                     leader.frames()));
  return start;
}

// {leader: {path, [clip], begin, end, [fps], [units]}, [start: {...}], variations, seed, sampling...}:
// a job whose result is the leader and its K partners, each as long as it.
Response GenerationHandlers::generate_partners(const json& body, const generate::Settings& settings,
                                               const OscPlayback& osc) {
  const Prime prime = primes_.read_spec(*field(body, "leader"), false, "leader");
  Clip leader = read_leader(prime);  // here, so that a bad leader or start is a 400 now, not a failed job
  Clip start = read_partner_start(body, leader);
  const std::string units = prime.units;
  return submitted(jobs_.submit("partners", [this, settings, osc, units, leader = std::move(leader),
                                            start = std::move(start)](const JobProgress& progress) {
    const std::vector<Clip> clips = generate::partners(*model_, leader, start, settings, osc.generating(progress));
    osc.play(clips.front(), model_->fps, progress);
    return json{{"kind", "partner"},
                {"leader", clip_view(leader)},
                {"start_frames", start.frames()},
                {"partners", variations_view(clips, settings.seed)},
                {"frames", leader.frames()},
                {"units", units},
                {"seed", settings.seed},
                {"sampling", generate::sampling_to_json(settings.sampling)}};
  }));
}

}  // namespace chor::serve
