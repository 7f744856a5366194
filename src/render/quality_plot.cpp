#include "render/quality_plot.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <vector>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "common/errors.hpp"

namespace chor::render {

using nlohmann::json;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// Reads eval.json's fields, naming each by its path in errors.
struct Reader {
  std::string file;

  [[noreturn]] void fail(const std::string& field, const std::string& what) const {
    throw InputError(file, 0, field, what);
  }
  static std::string join(const std::string& path, const std::string& key) {
    return path.empty() ? key : path + "." + key;
  }
  const json& member(const json& object, const std::string& path, const char* key) const {
    if (!object.is_object()) fail(path, "must be an object");
    if (!object.contains(key)) fail(join(path, key), "missing");
    return object.at(key);
  }
  const json& array(const json& object, const std::string& path, const char* key) const {
    const json& a = member(object, path, key);
    if (!a.is_array()) fail(join(path, key), "must be an array");
    return a;
  }
  // A number, or null (a figure chor eval could not take) as NaN.
  double number(const json& object, const std::string& path, const char* key) const {
    const json& v = member(object, path, key);
    if (v.is_null()) return kNaN;
    if (!v.is_number()) fail(join(path, key), fmt::format("must be a number or null, not {}", v.dump()));
    return v.get<double>();
  }
  std::string text(const json& object, const std::string& path, const char* key) const {
    const json& v = member(object, path, key);
    if (!v.is_string()) fail(join(path, key), "must be a string");
    return v.get<std::string>();
  }
};

// One method's line: a figure per minute.
struct Series {
  std::string key, label;
  std::vector<double> minute;
  std::vector<json> figures;  // each minute's object, read per measure
  std::string path;           // "methods.model.over_minutes"
};

std::optional<Series> read_series(const Reader& r, const json& methods, const char* key, bool required) {
  if (!methods.contains(key)) {
    if (required) r.fail(std::string("methods.") + key, "missing");
    return std::nullopt;
  }
  const std::string path = std::string("methods.") + key;
  const json& m = methods.at(key);
  const json& minutes = r.member(m, path, "over_minutes");
  if (minutes.is_null() && !required) return std::nullopt;
  if (!minutes.is_array() || minutes.empty())
    r.fail(path + ".over_minutes", "must be a non-empty array (an eval.json from chor eval with per-minute figures)");
  Series s{key, r.text(m, path, "label"), {}, {}, path + ".over_minutes"};
  for (std::size_t i = 0; i < minutes.size(); ++i) {
    s.minute.push_back(r.number(minutes[i], fmt::format("{}[{}]", s.path, i), "minute"));
    s.figures.push_back(minutes[i]);
  }
  return s;
}

// A target as eval.json's targets.checks holds it.
struct Check {
  std::string measure, rule, against, note;
  bool measured = false;
  std::optional<bool> met;
  double reference = kNaN, lo = -kInf, hi = kInf;
  double minutes = 0, minutes_met = 0, worst_minute = kNaN;
};

std::vector<Check> read_checks(const Reader& r, const json& eval) {
  const json& checks = r.array(r.member(eval, "", "targets"), "targets", "checks");
  std::vector<Check> out;
  for (std::size_t i = 0; i < checks.size(); ++i) {
    const json& c = checks[i];
    const std::string path = fmt::format("targets.checks[{}]", i);
    Check k;
    k.measure = r.text(c, path, "measure");
    k.rule = r.text(c, path, "rule");
    k.against = r.text(c, path, "against");
    const json& measured = r.member(c, path, "measured");
    if (!measured.is_boolean()) r.fail(path + ".measured", "must be true or false");
    k.measured = measured.get<bool>();
    const json& met = r.member(c, path, "met");
    if (met.is_boolean()) k.met = met.get<bool>();
    k.reference = r.number(c, path, "reference");
    const json& bound = r.array(c, path, "bound");
    if (bound.size() != 2) r.fail(path + ".bound", "must be [lo, hi]");
    const json ends = {{"lo", bound[0]}, {"hi", bound[1]}};
    if (const double lo = r.number(ends, path + ".bound", "lo"); !std::isnan(lo)) k.lo = lo;
    if (const double hi = r.number(ends, path + ".bound", "hi"); !std::isnan(hi)) k.hi = hi;
    k.minutes = r.number(c, path, "minutes");
    if (k.measured) {
      k.minutes_met = r.number(c, path, "minutes_met");
      k.worst_minute = r.number(c, path, "worst_minute");
    }
    if (c.contains("note") && c["note"].is_string()) k.note = c["note"].get<std::string>();
    out.push_back(std::move(k));
  }
  return out;
}

// "met", "not met (3/30 min, worst minute 7)", "not measured".
std::string verdict(const Check& c) {
  if (!c.measured || !c.met) return "not measured";
  if (*c.met) return "met";
  return fmt::format("not met ({:g}/{:g} min met, worst minute {:g})", c.minutes_met, c.minutes, c.worst_minute);
}

struct PanelSpec {
  const char* measure;
  const char* title;
  const char* unit;
  double scale;  // eval.json's unit to the axis's
};
constexpr PanelSpec kPanels[] = {
    {"stretch_cm", "Rigid-body stretch", "cm", 1},
    {"speed_mps", "Mean joint speed", "m/s", 1},
    {"jerk_mps3", "Jerk", "m/s^3", 1},
    {"skating_fraction", "Foot skating", "% of frame steps", 100},
    {"fid_k", "FID_k (kinetic, to training)", "FID", 1},
    {"fid_g", "FID_g (geometric, to training)", "FID", 1},
    {"novelty_m", "Novelty: to the nearest training 1 s", "m", 1},
    {"frozen_s", "Frozen seconds", "s", 1},
};

const Color kReal{0.35, 0.35, 0.35}, kTarget{0.2, 0.65, 0.3};

// The value axis from 0 (every measure is a size) to the largest thing drawn;
// logarithmic above the model's typical (median) figure when something drawn
// is over 10x it: a world-coordinates run's stretch grows to metres, and one
// minute's FID_k can jump 30-fold on a few windows of extreme accelerations.
Axis value_axis(const std::string& label, std::vector<double> model, double all_max) {
  Axis a{label, 0, std::isfinite(all_max) && all_max > 0 ? all_max * 1.1 : 1};
  std::erase_if(model, [](double v) { return !std::isfinite(v); });
  if (model.empty()) return a;
  std::nth_element(model.begin(), model.begin() + model.size() / 2, model.end());
  const double typical = model[model.size() / 2];
  if (typical > 0 && all_max > 10 * typical) {
    a.scale = Scale::Symlog;
    a.linear_width = std::pow(10.0, std::floor(std::log10(typical)));
    a.hi = a.inverse(a.forward(all_max) * 1.05);
  }
  return a;
}

Panel quality_panel(const Reader& r, const PanelSpec& spec, const std::vector<Series>& series,
                    const std::vector<Check>& checks, double real_fid, double minutes) {
  Panel p;
  p.title = spec.title;
  p.x = {"minute", 0.5, minutes + 0.5};
  p.x.integers = true;
  std::vector<double> model;
  double all_max = 0;
  for (std::size_t i = 0; i < series.size(); ++i) {
    const Series& s = series[i];
    Line l;
    l.color = palette(i);
    l.width = i == 0 ? 2.2 : 1.4;
    l.markers = true;
    for (std::size_t k = 0; k < s.figures.size(); ++k) {
      const double v = r.number(s.figures[k], fmt::format("{}[{}]", s.path, k), spec.measure) * spec.scale;
      l.x.push_back(s.minute[k]);
      l.y.push_back(v);
      if (!std::isfinite(v)) continue;
      all_max = std::max(all_max, v);
      if (i == 0) model.push_back(v);
    }
    p.lines.push_back(std::move(l));
    p.legend.push_back({s.label, palette(i), false, true});
  }
  std::vector<std::string> notes;
  // Real dance's FID is context (its few windows score high), not a target: it comes from its own figures.
  double real = std::string(spec.measure).rfind("fid_", 0) == 0 ? real_fid : kNaN;
  for (const Check& c : checks) {
    if (c.measure != spec.measure) continue;
    if (c.against == "real") {
      real = c.reference * spec.scale;
      const Band b{c.lo * spec.scale, c.hi * spec.scale, kTarget};
      p.bands.push_back(b);
      for (double end : {b.lo, b.hi})
        if (std::isfinite(end)) all_max = std::max(all_max, end);
      p.legend.push_back({"target: " + c.rule, kTarget, false, false, true});
      notes.push_back(verdict(c));
    } else {
      // Two comparisons share the title's line: the short verdict.
      const std::string v = !c.measured || !c.met ? "not measured"
                            : *c.met              ? "met"
                                                  : fmt::format("not met ({:g}/{:g} min)", c.minutes_met, c.minutes);
      notes.push_back(fmt::format("{}: {}", c.against == "paper" ? "paper" : "MSE LSTM", v));
    }
  }
  if (std::isfinite(real)) {
    p.lines.push_back({{0.5, minutes + 0.5}, {real, real}, kReal, 1.6, true});
    p.legend.push_back({"real held-out", kReal, true});
    all_max = std::max(all_max, real);
  }
  p.note = fmt::format("{}", fmt::join(notes, "; "));
  p.y = value_axis(spec.unit, std::move(model), all_max);
  return p;
}

// "--rigid --noise-frames 12", or what the paper samples with.
std::string sampling_flags(const Reader& r, const json& settings) {
  std::vector<std::string> flags;
  const json& s = settings;
  if (s.contains("rigid") && s["rigid"].is_boolean() && s["rigid"].get<bool>()) flags.push_back("--rigid");
  if (s.contains("hold_bones") && s["hold_bones"].is_boolean() && s["hold_bones"].get<bool>())
    flags.push_back("--hold-bones");
  if (s.contains("sampling") && s["sampling"].is_object()) {
    const json& m = s["sampling"];
    const double noise = r.number(m, "settings.sampling", "noise_frames");
    const double temperature = r.number(m, "settings.sampling", "temperature");
    const double sigma = r.number(m, "settings.sampling", "sigma_scale");
    if (noise > 0) flags.push_back(fmt::format("--noise-frames {:g}", noise));
    if (temperature != 1) flags.push_back(fmt::format("--temperature {:g}", temperature));
    if (sigma != 1) flags.push_back(fmt::format("--sigma-scale {:g}", sigma));
    if (m.contains("most_likely") && m["most_likely"].is_boolean() && m["most_likely"].get<bool>())
      flags.push_back("--most-likely");
  }
  return flags.empty() ? "unbiased sampling" : fmt::format("{}", fmt::join(flags, " "));
}

// Issue 30's classifier two-sample test, where the report has it: accuracy on
// all features (1) and each group (2-6), the model's and real's (the training
// clips against the held-out windows), chance at 0.5 and the target at most 0.85.
std::optional<Panel> classifier_panel(const Reader& r, const json& methods) {
  static constexpr const char* kGroups[] = {"pose", "speed", "acceleration", "jerk", "root_path"};
  const auto accuracies = [&](const char* key) {
    std::vector<double> y;
    if (!methods.contains(key) || !methods[key].contains("classifier") || !methods[key]["classifier"].is_object())
      return y;
    const std::string path = std::string("methods.") + key + ".classifier";
    const json& c = methods[key]["classifier"];
    y.push_back(r.number(c, path, "accuracy"));
    for (const char* g : kGroups) y.push_back(r.number(r.member(c, path, "groups"), path + ".groups", g));
    return y;
  };
  const std::vector<double> model = accuracies("model"), real = accuracies("real");
  if (model.empty()) return std::nullopt;
  Panel p;
  p.title = "Classifier: generated vs real held-out 2-s windows";
  p.x = {"1 all 2 pose 3 speed 4 accel 5 jerk 6 root", 0.5, 6.5};
  p.x.integers = true;
  p.y = {"accuracy (0.5: chance)", 0.4, 1.02};
  p.bands.push_back({0.4, 0.85, kTarget});
  p.legend.push_back({"target (all): at most 0.85", kTarget, false, false, true});
  const std::vector<double> x = {1, 2, 3, 4, 5, 6};
  p.lines.push_back({x, model, palette(0), 2.2, false, true});
  p.legend.push_back({"model", palette(0), false, true});
  if (!real.empty()) {
    p.lines.push_back({x, real, kReal, 1.6, true, true});
    p.legend.push_back({"real: training clips vs held-out", kReal, true, true});
  }
  p.note = model[0] <= 0.85 ? "met" : fmt::format("not met ({:.3f})", model[0]);
  return p;
}

}  // namespace

Figure quality_figure(const json& eval, const std::string& file) {
  const Reader r{file};
  if (!eval.is_object() || !eval.contains("format") || eval["format"] != "chor.eval")
    r.fail("format", "is not \"chor.eval\" (a report of chor eval -o)");
  const json& methods = r.member(eval, "", "methods");
  std::vector<Series> series;
  series.push_back(*read_series(r, methods, "model", true));
  for (const char* key : {"mse_baseline", "paper"})
    if (auto s = read_series(r, methods, key, false)) series.push_back(std::move(*s));
  const std::vector<Check> checks = read_checks(r, eval);
  double real_fid_k = kNaN, real_fid_g = kNaN;
  if (methods.contains("real") && methods["real"].contains("distribution") &&
      methods["real"]["distribution"].is_object()) {
    real_fid_k = r.number(methods["real"]["distribution"], "methods.real.distribution", "fid_k");
    real_fid_g = r.number(methods["real"]["distribution"], "methods.real.distribution", "fid_g");
  }
  double minutes = 1;
  for (const Series& s : series)
    for (double m : s.minute) minutes = std::max(minutes, m);

  Figure f;
  f.columns = 2;
  f.width = 1600;
  f.height = 1500;
  const json& model = r.member(eval, "", "model");
  const json& settings = r.member(eval, "", "settings");
  f.title = fmt::format("Quality of {} over {:g} minute(s), {}", r.text(model, "model", "run"), minutes,
                        eval.contains("date") && eval["date"].is_string() ? eval["date"].get<std::string>() : "undated");
  std::size_t measured = 0, met = 0;
  for (const Check& c : checks) {
    measured += c.measured;
    met += c.measured && c.met && *c.met;
  }
  f.subtitle = fmt::format(
      "{:g} prime(s) x {:g} variation(s) x {:g} s from held-out phrases; {}; targets met: {} of {} measured "
      "(each overall and in every minute)",
      r.number(settings, "settings", "primes"), r.number(settings, "settings", "variations"),
      r.number(settings, "settings", "seconds"), sampling_flags(r, settings), met, measured);
  for (const PanelSpec& spec : kPanels)
    f.panels.push_back(quality_panel(r, spec, series, checks,
                                     spec.measure == std::string("fid_k") ? real_fid_k : real_fid_g, minutes));
  if (auto p = classifier_panel(r, methods)) f.panels.push_back(std::move(*p));
  return f;
}

}  // namespace chor::render
