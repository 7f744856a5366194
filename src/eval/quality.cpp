#include "eval/quality.hpp"

#include <cmath>

#include <fmt/format.h>

namespace chor::eval {

using nlohmann::json;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// The figures by name, in the order eval.json lists them.
struct Field {
  const char* name;
  double QualityFigures::*member;
};
constexpr Field kFields[] = {
    {"stretch_cm", &QualityFigures::stretch_cm},         {"speed_mps", &QualityFigures::speed_mps},
    {"frozen_fraction", &QualityFigures::frozen_fraction}, {"frozen_s", &QualityFigures::frozen_s},
    {"jerk_mps3", &QualityFigures::jerk_mps3},           {"skating_fraction", &QualityFigures::skating_fraction},
    {"novelty_m", &QualityFigures::novelty_m},           {"fid_k", &QualityFigures::fid_k},
    {"fid_g", &QualityFigures::fid_g}};

json number(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

QualityFigures measured(const ClipSet& clips, const MinuteReference& ref, std::size_t& windows) {
  QualityFigures f;
  f.stretch_cm = distance_deviation(clips, ref.rigid.pairs, ref.rigid.length_m).mean_m * 100;
  const Energy e = motion_energy(clips, ref.freeze_below_mps);
  f.speed_mps = e.mean_mps;
  f.frozen_fraction = e.frozen_fraction;
  f.frozen_s = e.windows ? e.frozen_fraction * static_cast<double>(e.windows) * e.window_s : QualityFigures::kNaN;
  f.jerk_mps3 = mean_jerk(clips);
  f.skating_fraction = foot_skating(clips, ref.feet).fraction;
  if (const auto n = novelty(clips, ref.novelty)) f.novelty_m = n->mean_m;
  windows = 0;
  if (ref.distribution)
    if (const auto d = distribution(clips, *ref.distribution)) {
      f.fid_k = d->fid_k;
      f.fid_g = d->fid_g;
      windows = d->windows;
    }
  return f;
}

}  // namespace

QualityFigures quality_figures(const ClipSet& clips, const MinuteReference& reference) {
  std::size_t windows = 0;
  return measured(clips, reference, windows);
}

std::vector<MinuteFigures> over_minutes(const ClipSet& clips, const MinuteReference& reference, double minute_s) {
  std::vector<MinuteFigures> out;
  for (std::size_t k = 0;; ++k) {
    std::vector<Clip> pieces;  // this minute's frames of each clip (a few MB a minute)
    MinuteFigures m;
    m.minute = static_cast<int>(k + 1);
    for (const Clip* c : clips.clips) {
      const std::size_t per = window_frames(c->fps, minute_s), begin = k * per;
      const std::size_t end = std::min(c->frames(), begin + per);
      // Under 1 s holds no energy window: such a tail is left out, as motion_energy leaves it.
      if (end <= begin || end - begin < window_frames(c->fps, 1)) continue;
      pieces.push_back(slice_frames(*c, begin, end));
      m.seconds += static_cast<double>(end - begin) / c->fps;
    }
    // Pieces only shrink with k: once no clip holds a second of minute k, none holds a later one.
    if (pieces.empty()) break;
    m.clips = pieces.size();
    m.figures = measured(ClipSet(pieces), reference, m.windows);
    out.push_back(m);
  }
  return out;
}

// ---------------------------------------------------------------- targets

bool Bound::holds(double v) const {
  if (!std::isfinite(v) || std::isnan(lo) || std::isnan(hi)) return false;
  return strict ? lo < v && v < hi : lo <= v && v <= hi;
}

double Bound::excess(double v) const {
  if (!std::isfinite(v) || std::isnan(lo) || std::isnan(hi)) return kInf;
  // Signed, relative to the end: negative inside, so that among minutes that
  // all meet a target the worst is the one nearest to failing it.
  double worst = -kInf;
  if (std::isfinite(hi)) worst = std::max(worst, hi != 0 ? (v - hi) / std::abs(hi) : v - hi);
  if (std::isfinite(lo)) worst = std::max(worst, lo != 0 ? (lo - v) / std::abs(lo) : lo - v);
  return worst;
}

namespace {

struct TargetSpec {
  std::string measure, label, rule;
  double QualityFigures::*field;
};

// Checks the overall figure against `overall` and each minute against
// bound_of(minute): real's level for all, or the compared method's same minute.
template <typename BoundOf>
TargetCheck check(const TargetSpec& spec, const MethodQuality& model, const char* against, const Bound& overall,
                  double reference, BoundOf bound_of) {
  TargetCheck t;
  t.measure = spec.measure;
  t.label = spec.label;
  t.rule = spec.rule;
  t.against = against;
  t.value = model.overall.*spec.field;
  t.reference = reference;
  t.bound = overall;
  t.overall_met = overall.holds(t.value);
  double worst = -kInf;
  for (const MinuteFigures& m : model.minutes) {
    const Bound b = bound_of(m.minute);
    const double v = m.figures.*spec.field;
    ++t.minutes;
    t.minutes_met += b.holds(v);
    if (const double e = b.excess(v); t.worst_minute == 0 || e > worst) {
      worst = e;
      t.worst_minute = m.minute;
      t.worst_value = v;
      t.worst_bound_lo = b.lo;
      t.worst_bound_hi = b.hi;
    }
  }
  t.met = t.overall_met && t.minutes_met == t.minutes;
  return t;
}

// lo_factor / hi_factor times real's figure; NaN factors leave that end open.
TargetCheck against_real(const TargetSpec& spec, const MethodQuality& model, const QualityFigures& real,
                         double lo_factor, double hi_factor) {
  const double r = real.*spec.field;
  const Bound b{std::isnan(lo_factor) ? -kInf : lo_factor * r, std::isnan(hi_factor) ? kInf : hi_factor * r};
  TargetCheck t = check(spec, model, "real", b, r, [&](int) { return b; });
  if (!std::isfinite(r)) {
    t.measured = false;
    t.met = false;
    t.note = "not measured: real held-out dance has no such figure";
  }
  return t;
}

// Below the other method's FID, overall and minute by minute.
TargetCheck beats(const TargetSpec& spec, const MethodQuality& model, const MethodQuality* other, const char* key,
                  const char* missing) {
  if (!other) {
    TargetCheck t = check(spec, model, key, Bound{}, QualityFigures::kNaN, [](int) { return Bound{}; });
    t.measured = false;
    t.met = false;
    t.overall_met = false;
    t.minutes_met = 0;
    t.note = fmt::format("not measured: {}", missing);
    return t;
  }
  auto below = [&](double v) { return Bound{-kInf, std::isfinite(v) ? v : QualityFigures::kNaN, true}; };
  return check(spec, model, key, below(other->overall.*spec.field), other->overall.*spec.field, [&](int minute) {
    for (const MinuteFigures& m : other->minutes)
      if (m.minute == minute) return below(m.figures.*spec.field);
    return below(QualityFigures::kNaN);  // the other method has no such minute: not beaten
  });
}

}  // namespace

std::vector<TargetCheck> quality_targets(const MethodQuality& model, const QualityFigures& real,
                                         const MethodQuality* mse, const MethodQuality* paper) {
  const double open = QualityFigures::kNaN;
  std::vector<TargetCheck> out;
  out.push_back(against_real({"stretch_cm", "rigid-body stretch", "at most 2x real", &QualityFigures::stretch_cm},
                             model, real, open, 2));
  out.push_back(against_real(
      {"speed_mps", "mean joint speed", "within 0.7x-1.5x real", &QualityFigures::speed_mps}, model, real, 0.7, 1.5));
  // "None", whatever real's own figure: a frozen second is the MSE failure this benchmark guards against.
  TargetSpec frozen{"frozen_s", "frozen seconds", "none", &QualityFigures::frozen_s};
  const Bound none{-kInf, 0};
  out.push_back(check(frozen, model, "real", none, real.frozen_s, [&](int) { return none; }));
  out.push_back(
      against_real({"jerk_mps3", "jerk", "at most 2x real", &QualityFigures::jerk_mps3}, model, real, open, 2));
  out.push_back(against_real({"skating_fraction", "foot skating", "at most 1.5x real",
                              &QualityFigures::skating_fraction},
                             model, real, open, 1.5));
  out.push_back(against_real({"novelty_m", "novelty (to nearest training 1 s)", "at least real's",
                              &QualityFigures::novelty_m},
                             model, real, 1, open));
  const char* no_mse = "no --baseline (an MSE LSTM run, chor train --loss mse)";
  const char* no_paper = "no --paper (an MDN run trained in world coordinates, the paper's recipe)";
  for (const auto& [measure, field] : {std::pair{"fid_k", &QualityFigures::fid_k}, {"fid_g", &QualityFigures::fid_g}}) {
    const std::string name = measure == std::string("fid_k") ? "FID_k" : "FID_g";
    out.push_back(
        beats({measure, name + " vs the MSE LSTM", "below the MSE LSTM's", field}, model, mse, "mse_baseline", no_mse));
    out.push_back(beats({measure, name + " vs the paper's setup", "below the paper's plain setup's", field}, model,
                        paper, "paper", no_paper));
  }
  return out;
}

json to_json(const MinuteFigures& m) {
  json j = {{"minute", m.minute}, {"seconds", m.seconds}, {"clips", m.clips}, {"windows", m.windows}};
  for (const Field& f : kFields) j[f.name] = number(m.figures.*f.member);
  return j;
}

json to_json(const TargetCheck& t) {
  auto end = [](double v) { return std::isnan(v) || std::isinf(v) ? json(nullptr) : json(v); };
  json j = {{"measure", t.measure},
            {"label", t.label},
            {"rule", t.rule},
            {"against", t.against},
            {"measured", t.measured},
            {"value", number(t.value)},
            {"reference", number(t.reference)},
            {"bound", {end(t.bound.lo), end(t.bound.hi)}},
            {"overall_met", t.measured ? json(t.overall_met) : json(nullptr)},
            {"minutes", t.minutes},
            {"minutes_met", t.measured ? json(t.minutes_met) : json(nullptr)},
            {"worst_minute", t.worst_minute && t.measured ? json(t.worst_minute) : json(nullptr)},
            {"worst_value", t.measured ? number(t.worst_value) : json(nullptr)},
            {"worst_bound", {end(t.worst_bound_lo), end(t.worst_bound_hi)}},
            {"met", t.measured ? json(t.met) : json(nullptr)}};
  if (!t.note.empty()) j["note"] = t.note;
  return j;
}

}  // namespace chor::eval
