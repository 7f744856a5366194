// chor eval's report as JSON (the "chor.eval" format that chor plot --quality reads).
#include <cmath>

#include "eval/evaluate.hpp"
#include "generate/settings.hpp"

namespace chor::eval {

using nlohmann::json;

namespace {

json number(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

json numbers(const std::vector<double>& values, double scale = 1) {
  json a = json::array();
  for (double v : values) a.push_back(number(v * scale));
  return a;
}

json to_json(const Validation& v) {
  return {{"nll_per_frame", number(v.nll_per_frame)},
          {"nll_per_dim", number(v.nll_per_dim)},
          {"mse", number(v.mse)},
          {"windows", v.windows},
          {"window_frames", v.window_frames}};
}

json to_json(const DistanceDeviation& d) {
  return {{"mean_cm", number(d.mean_m * 100)},
          {"mean_percent", number(d.mean_percent)},
          {"p95_cm", number(d.p95_m * 100)},
          {"window_s", d.window_s},
          {"over_time_cm", numbers(d.over_time_m, 100)}};
}

json to_json(const Distribution& d) {
  return {{"windows", d.windows},     {"fid_k", number(d.fid_k)}, {"fid_g", number(d.fid_g)},
          {"div_k", number(d.div_k)}, {"div_g", number(d.div_g)}, {"pfc", number(d.pfc)}};
}

json to_json(const MotionFigures& m) {
  json j = {
      {"clips", m.clips},
      {"seconds", m.seconds},
      {"bone_deviation", to_json(m.bones)},
      {"rigid_stretch", to_json(m.stretch)},
      {"energy",
       {{"mean_mps", number(m.energy.mean_mps)},
        {"min_window_mps", number(m.energy.min_window_mps)},
        {"frozen_fraction", number(m.energy.frozen_fraction)},
        {"freeze_below_mps", number(m.energy.freeze_below_mps)},
        {"windows", m.energy.windows},
        {"window_s", m.energy.window_s},
        {"over_time_mps", numbers(m.energy.over_time_mps)}}},
      {"jerk_mps3", number(m.jerk_mps3)},
      {"foot_skating", {{"fraction", number(m.feet.fraction)}, {"contact_fraction", number(m.feet.contact_fraction)}}},
      {"grounding", to_json(m.grounding)},
      {"classifier", m.classifier ? to_json(*m.classifier) : json(nullptr)},
      {"diversity", nullptr},
      {"novelty", nullptr},
      {"distribution", m.distribution ? to_json(*m.distribution) : json(nullptr)},
      {"over_minutes", nullptr}};
  if (!m.minutes.empty()) {
    j["over_minutes"] = json::array();
    for (const MinuteFigures& minute : m.minutes) j["over_minutes"].push_back(to_json(minute));
  }
  if (m.diversity)
    j["diversity"] = {{"mean_m", number(m.diversity->mean_m)},
                      {"pairs", m.diversity->pairs},
                      {"window_s", m.diversity->window_s},
                      {"over_time_m", numbers(m.diversity->over_time_m)}};
  if (m.novelty)
    j["novelty"] = {{"mean_m", number(m.novelty->mean_m)},
                    {"median_m", number(m.novelty->median_m)},
                    {"min_m", number(m.novelty->min_m)},
                    {"windows", m.novelty->queries}};
  return j;
}

json to_json(const DistributionReference& d) {
  json smpl = json::object();
  for (std::size_t s = 0; s < kSmplJoints; ++s) smpl[kSmplJointNames[s]] = smpl_source_names(s);
  return {{"window_s", d.options.window_s},
          {"hop_s", d.options.hop_s},
          {"training_windows", d.windows},
          {"min_feature_std", kMinFeatureStd},
          {"div_k", number(d.div_k)},
          {"div_g", number(d.div_g)},
          {"pfc", number(d.pfc)},
          {"halves",
           {{"windows", {d.halves_windows[0], d.halves_windows[1]}},
            {"fid_k", number(d.halves_fid_k)},
            {"fid_g", number(d.halves_fid_g)}}},
          {"smpl_from", smpl}};
}

json to_json(const Reference& r) {
  json bones = json::object();
  for (std::size_t b = 0; b < r.bones.size(); ++b) bones[r.bones[b]] = number(r.bone_lengths_m[b]);
  json rigid = json::object(), spread = json::object();
  for (std::size_t p = 0; p < r.rigid.size(); ++p) {
    rigid[r.rigid[p]] = number(r.rigid_pairs.length_m[p]);
    spread[r.rigid[p]] = number(r.rigid_pairs.spread[p]);
  }
  json floor = json::object();
  for (std::size_t f = 0; f < r.foot_joints.size(); ++f) floor[r.foot_joints[f]] = number(r.feet.floor_m[f]);
  return {{"from", "training frames"},
          {"bone_lengths_m", bones},
          {"rigid_pairs_m", rigid},
          {"rigid_pair_spread", spread},
          {"rigid_max_spread", kRigidSpread},
          {"foot_floor_m", floor},
          {"foot_contact_margin_m", r.feet.margin_m},
          {"foot_slide_mps", r.feet.slide_mps},
          {"energy_mps", number(r.energy_mps)},
          {"freeze_below_mps", number(r.freeze_below_mps)},
          {"novelty",
           {{"training_windows", r.novelty_windows},
            {"window_s", r.novelty.window_s},
            {"frame_step", r.novelty.frame_step}}},
          {"distribution", r.distribution ? to_json(*r.distribution) : json(nullptr)},
          {"classifier", to_json(r.classifier)}};
}

}  // namespace

json to_json(const Report& r) {
  json primes = json::array();
  for (const Prime& p : r.primes) primes.push_back({{"clip", p.clip}, {"frames", {p.begin, p.end}}});
  json methods = json::object();
  for (const Method& m : r.methods) {
    json j = {{"label", m.label}, {"run", m.run.empty() ? json(nullptr) : json(m.run)}, {"validation", nullptr}};
    if (m.validation) j["validation"] = to_json(*m.validation);
    j.update(to_json(m.motion));
    methods[m.key] = j;
  }
  json settings = {{"primes", r.settings.primes},
                   {"prime_seconds", r.settings.prime_seconds},
                   {"seconds", r.settings.seconds}};
  settings.update(generate::to_json(r.settings.generation));  // variations, seed, sampling, ... (settings.hpp)
  json targets = json::array();
  for (const TargetCheck& t : r.targets) targets.push_back(to_json(t));
  return {{"format", "chor.eval"},
          {"version", 1},
          {"model", {{"run", r.model_run}, {"checkpoint", r.checkpoint}, {"step", r.step}}},
          {"corpus", r.corpus},
          {"date", r.date},
          {"fps", r.fps},
          {"settings", settings},
          {"primes", primes},
          {"reference", to_json(r.reference)},
          {"methods", methods},
          {"targets", {{"method", "model"}, {"against", "real"}, {"minute_s", 60}, {"checks", targets}}},
          {"notes", r.notes}};
}

}  // namespace chor::eval
