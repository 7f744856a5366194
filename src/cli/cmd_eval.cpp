// chor eval: a trained run (and its baselines) on a corpus's held-out dance:
// validation NLL, then generated minutes measured beside real dance.
#include <cmath>
#include <cstdio>
#include <filesystem>

#include <fmt/format.h>

#include "cli/commands.hpp"
#include "common/atomic_file.hpp"
#include "common/errors.hpp"
#include "eval/duet.hpp"
#include "eval/vocabulary_eval.hpp"
#include "eval/evaluate.hpp"
#include "generate/generate.hpp"
#include "cli/motion_files.hpp"

namespace chor::cli {

namespace fs = std::filesystem;

namespace {

struct EvalArgs {
  std::string model, corpus, baseline, paper, output;
  eval::Settings settings;
  bool quiet = false;
  bool duet = false;            // a partner model on a couple corpus (eval/duet.hpp)
  bool vocabulary = false;      // a movement vocabulary on a corpus (eval/vocabulary_eval.hpp)
  double start_seconds = 1;     // with --duet: the real follower's, before the partner dances
};

constexpr int kLabelWidth = 40, kColumnWidth = 18;

std::string figure(double v, int decimals) { return std::isfinite(v) ? fmt::format("{:.{}f}", v, decimals) : "-"; }

void print_heading(const std::string& label) { fmt::print("  {}\n", label); }

// One table row: a label, then a figure per method.
template <typename Get>
void print_row(const eval::Report& r, const std::string& label, Get get) {
  fmt::print("  {:<{}}", label, kLabelWidth);
  for (const eval::Method& m : r.methods) fmt::print("{:>{}}", get(m), kColumnWidth);
  fmt::print("\n");
}

void print_validation(const eval::Report& r) {
  const eval::Method& model = r.methods.front();
  const std::string title =
      fmt::format("validation: {} windows of {} frames", model.validation->windows, model.validation->window_frames);
  fmt::print("\n{:<{}}{:>12}{:>12}{:>12}\n", title, kLabelWidth, "NLL/frame", "NLL/dim", "MSE/value");
  for (const eval::Method& m : r.methods)
    if (m.validation)
      fmt::print("  {:<{}}{:>12}{:>12}{:>12}\n", m.label, kLabelWidth - 2, figure(m.validation->nll_per_frame, 3),
                 figure(m.validation->nll_per_dim, 4), figure(m.validation->mse, 4));
}

// Means of `group` consecutive windows of a series (its gaps left out).
std::vector<double> regroup(const std::vector<double>& series, std::size_t group) {
  std::vector<double> out;
  for (std::size_t first = 0; first < series.size(); first += group) {
    double sum = 0, n = 0;
    for (std::size_t k = first; k < std::min(series.size(), first + group); ++k)
      if (std::isfinite(series[k])) {
        sum += series[k];
        ++n;
      }
    out.push_back(n > 0 ? sum / n : NAN);
  }
  return out;
}

// A figure per stretch of time, one row each: the drift and freezing the paper's Figure 3 shows.
template <typename Series>
void print_over_time(const eval::Report& r, double window_s, int decimals, Series series) {
  std::vector<std::vector<double>> all;
  std::size_t windows = 0;
  for (const eval::Method& m : r.methods) {
    all.push_back(series(m));
    windows = std::max(windows, all.back().size());
  }
  for (std::size_t k = 0; k < windows; ++k) {
    fmt::print("  {:<{}}", fmt::format("  {:g}-{:g} s", k * window_s, (k + 1) * window_s), kLabelWidth);
    for (const auto& s : all) fmt::print("{:>{}}", figure(k < s.size() ? s[k] : NAN, decimals), kColumnWidth);
    fmt::print("\n");
  }
}

// Mean, percent, p95 and over-time rows of one distance deviation (bones, rigid pairs).
template <typename Get>
void print_deviation(const eval::Report& r, const std::string& name, const std::string& of, Get get) {
  print_row(r, name + ", mean (cm)", [&](const auto& m) { return figure(get(m).mean_m * 100, 2); });
  print_row(r, fmt::format("{}, mean (% of {})", name, of),
            [&](const auto& m) { return figure(get(m).mean_percent, 1); });
  print_row(r, name + ", 95th percentile (cm)", [&](const auto& m) { return figure(get(m).p95_m * 100, 2); });
  print_heading(name + " over time (cm):");
  print_over_time(r, get(r.methods.front()).window_s, 2, [&](const eval::Method& m) {
    std::vector<double> cm = get(m).over_time_m;
    for (double& v : cm) v *= 100;
    return cm;
  });
}

// FID, Div and PFC rows, "-" where a method has none; then the reference's own levels.
void print_distribution(const eval::Report& r) {
  const auto& ref = r.reference.distribution;
  if (!ref) return;
  auto row = [&](const std::string& label, int decimals, double eval::Distribution::*field) {
    print_row(r, label, [&](const eval::Method& m) {
      return m.motion.distribution ? figure((*m.motion.distribution).*field, decimals) : std::string("-");
    });
  };
  print_row(r, fmt::format("feature windows ({:g} s, every {:g} s)", ref->options.window_s, ref->options.hop_s),
            [](const eval::Method& m) {
              return m.motion.distribution ? fmt::format("{}", m.motion.distribution->windows) : std::string("-");
            });
  row("FID_k, kinetic, to training", 2, &eval::Distribution::fid_k);
  row("FID_g, geometric, to training", 2, &eval::Distribution::fid_g);
  row("Div_k, kinetic diversity", 2, &eval::Distribution::div_k);
  row("Div_g, geometric diversity", 2, &eval::Distribution::div_g);
  row("PFC, foot contact (x 10^4, lower better)", 3, &eval::Distribution::pfc);
  fmt::print(
      "  training windows: {}; Div_k {}, Div_g {}, PFC {}; FID of two halves of the training clips "
      "({} and {} windows): FID_k {}, FID_g {} (the noise floor)\n",
      ref->windows, figure(ref->div_k, 2), figure(ref->div_g, 2), figure(ref->pfc, 3), ref->halves_windows[0],
      ref->halves_windows[1], figure(ref->halves_fid_k, 2), figure(ref->halves_fid_g, 2));
}

// The classifier two-sample test's accuracy, all features and each group; real's column: training clips against it.
void print_classifier(const eval::Report& r) {
  const auto& o = r.reference.classifier;
  print_heading(fmt::format("classifier vs real held-out ({:g}-s windows every {:g} s, {}-fold; 0.5 is chance):",
                            o.window_s, o.hop_s, o.folds));
  const auto accuracy = [](const eval::Method& m, int g) {
    if (!m.motion.classifier) return std::string("-");
    return figure(g < 0 ? m.motion.classifier->accuracy : m.motion.classifier->group_accuracy[g], 3);
  };
  print_row(r, "  windows of each", [](const eval::Method& m) {
    return m.motion.classifier ? fmt::format("{}", m.motion.classifier->windows) : std::string("-");
  });
  print_row(r, "  all features", [&](const eval::Method& m) { return accuracy(m, -1); });
  for (std::size_t g = 0; g < eval::kFeatureGroups; ++g)
    print_row(r, fmt::format("  {}", eval::feature_group_name(static_cast<eval::FeatureGroup>(g))),
              [&](const eval::Method& m) { return accuracy(m, static_cast<int>(g)); });
}

void print_motion(const eval::Report& r) {
  fmt::print("\n{:<{}}",
             fmt::format("{} prime(s) x {} variation(s), {:g} s each", r.primes.size(), r.settings.generation.variations,
                         r.settings.seconds),
             kLabelWidth + 2);
  for (const eval::Method& m : r.methods) fmt::print("{:>{}}", m.label, kColumnWidth);
  fmt::print("\n");
  print_deviation(r, "bone deviation", "bone",
                  [](const eval::Method& m) -> const eval::DistanceDeviation& { return m.motion.bones; });
  print_deviation(r, "rigid stretch", "distance",
                  [](const eval::Method& m) -> const eval::DistanceDeviation& { return m.motion.stretch; });
  const double bone_window = r.methods.front().motion.bones.window_s;
  print_row(r, "energy, mean joint speed (m/s)", [](const auto& m) { return figure(m.motion.energy.mean_mps, 3); });
  print_heading(fmt::format("energy over time, per {:g} s (m/s):", bone_window));
  // The 1-s windows averaged over the stretches the bone figures use.
  print_over_time(r, bone_window, 3, [&](const eval::Method& m) {
    const double per = std::max(1.0, std::round(bone_window / m.motion.energy.window_s));
    return regroup(m.motion.energy.over_time_mps, static_cast<std::size_t>(per));
  });
  print_row(r, "energy, stillest 1 s (m/s)", [](const auto& m) { return figure(m.motion.energy.min_window_mps, 3); });
  print_row(r, fmt::format("frozen 1-s windows, < {:.3f} m/s (%)", r.reference.freeze_below_mps),
            [](const auto& m) { return figure(m.motion.energy.frozen_fraction * 100, 1); });
  print_row(r, "jerk (m/s^3)", [](const auto& m) { return figure(m.motion.jerk_mps3, 1); });
  print_row(r, "foot skating (% of frames)", [](const auto& m) { return figure(m.motion.feet.fraction * 100, 1); });
  print_row(r, "a foot on the floor (% of frames)",
            [](const auto& m) { return figure(m.motion.feet.contact_fraction * 100, 1); });
  print_row(r, fmt::format("foot on its floor, {:g} cm (% of frames)", eval::kGroundMargin * 100),
            [](const auto& m) { return figure(m.motion.grounding.on_floor_fraction * 100, 1); });
  print_row(r, "root above its floor, median (m)",
            [](const auto& m) { return figure(m.motion.grounding.root_height_m, 3); });
  print_row(r, "knee angle, median (degrees)",
            [](const auto& m) { return figure(m.motion.grounding.knee_angle_deg, 1); });
  print_row(r, "diversity across variations (m)",
            [](const auto& m) { return m.motion.diversity ? figure(m.motion.diversity->mean_m, 3) : "-"; });
  print_row(r, "novelty: to nearest training 1 s (m)",
            [](const auto& m) { return m.motion.novelty ? figure(m.motion.novelty->mean_m, 3) : "-"; });
  print_row(r, "novelty: nearest of all (m)",
            [](const auto& m) { return m.motion.novelty ? figure(m.motion.novelty->min_m, 3) : "-"; });
  print_distribution(r);
  print_classifier(r);
}

// The model's quality figures minute by minute: where a long generation drifts or freezes.
void print_minutes(const eval::Report& r) {
  const eval::Method& model = r.methods.front();
  if (model.motion.minutes.empty()) return;
  fmt::print("\n{} per minute{:>10}{:>10}{:>8}{:>10}{:>10}{:>10}{:>11}{:>11}\n", model.label, "stretch", "speed",
             "frozen", "jerk", "skating", "novelty", "FID_k", "FID_g");
  fmt::print("{:<{}}{:>10}{:>10}{:>8}{:>10}{:>10}{:>10}\n", "", model.label.size() + 11, "(cm)", "(m/s)", "(s)",
             "(m/s^3)", "(%)", "(m)");
  for (const eval::MinuteFigures& m : model.motion.minutes) {
    const eval::QualityFigures& q = m.figures;
    fmt::print("  minute {:<{}}{:>10}{:>10}{:>8}{:>10}{:>10}{:>10}{:>11}{:>11}\n", m.minute, model.label.size() + 2,
               figure(q.stretch_cm, 2), figure(q.speed_mps, 3), figure(q.frozen_s, 0), figure(q.jerk_mps3, 0),
               figure(q.skating_fraction * 100, 1), figure(q.novelty_m, 3), figure(q.fid_k, 1), figure(q.fid_g, 1));
  }
}

// A target's figure as the table shows it: percentages for fractions.
std::string target_figure(const std::string& measure, double v) {
  if (measure == "skating_fraction") return std::isfinite(v) ? fmt::format("{:.1f}%", v * 100) : "-";
  if (measure == "frozen_s") return figure(v, 0);
  if (measure == "speed_mps" || measure == "novelty_m") return figure(v, 3);
  if (measure == "stretch_cm") return figure(v, 2);
  return figure(v, 1);
}

// Every target: the model's overall figure, the level it is held to, met or not, and its worst minute.
void print_targets(const eval::Report& r) {
  if (r.targets.empty()) return;
  fmt::print("\ntargets ({}, every minute and overall, against real held-out dance)\n", r.methods.front().label);
  fmt::print("  {:<34}{:>10}{:>10}  {:<34}{:<16}{}\n", "measure", "value", "real/ref", "target", "met", "worst minute");
  for (const eval::TargetCheck& t : r.targets) {
    const std::string met =
        !t.measured ? "not measured" : t.met ? "yes" : fmt::format("no ({}/{} min)", t.minutes_met, t.minutes);
    const std::string worst = t.measured && t.worst_minute
                                  ? fmt::format("{} ({})", t.worst_minute, target_figure(t.measure, t.worst_value))
                                  : "-";
    fmt::print("  {:<34}{:>10}{:>10}  {:<34}{:<16}{}\n", t.label, target_figure(t.measure, t.value),
               target_figure(t.measure, t.reference), t.rule, met, worst);
  }
  for (const eval::TargetCheck& t : r.targets)
    if (!t.note.empty()) fmt::print("  {}: {}\n", t.label, t.note);
}

// Issue 30's figures of the model beside real held-out dance's, and the targets for them.
void print_realism(const eval::Report& r) {
  const eval::Method* real = r.find("real");
  if (!real) return;
  const eval::Method& model = r.methods.front();
  fmt::print("\nrealism ({} against real held-out dance; its classifier level: the training clips against it)\n",
             model.label);
  fmt::print("  {:<34}{:>10}{:>10}  {:<28}{}\n", "measure", "value", "real", "target (issue 30)", "met");
  const auto row = [](const std::string& label, double v, double ref, int decimals, const std::string& rule, bool ok) {
    const bool known = std::isfinite(v) && std::isfinite(ref);
    fmt::print("  {:<34}{:>10}{:>10}  {:<28}{}\n", label, figure(v, decimals), figure(ref, decimals), rule,
               rule == "-" ? "-" : !known ? "not measured" : ok ? "yes" : "no");
  };
  const auto acc = [](const eval::Method& m, int g) {
    if (!m.motion.classifier) return eval::Grounding::kNaN;
    return g < 0 ? m.motion.classifier->accuracy : m.motion.classifier->group_accuracy[g];
  };
  row("classifier accuracy, all features", acc(model, -1), acc(*real, -1), 3, "at most 0.85", acc(model, -1) <= 0.85);
  for (std::size_t g = 0; g < eval::kFeatureGroups; ++g)
    row(fmt::format("  {}", eval::feature_group_name(static_cast<eval::FeatureGroup>(g))), acc(model, static_cast<int>(g)),
        acc(*real, static_cast<int>(g)), 3, "-", false);
  const eval::Grounding &gm = model.motion.grounding, &gr = real->motion.grounding;
  row("foot on its floor (%)", 100 * gm.on_floor_fraction, 100 * gr.on_floor_fraction, 1, "within 0.7x-1.3x real",
      gm.on_floor_fraction >= 0.7 * gr.on_floor_fraction && gm.on_floor_fraction <= 1.3 * gr.on_floor_fraction);
  row("root above its floor, median (m)", gm.root_height_m, gr.root_height_m, 3, "within 3 cm of real",
      std::abs(gm.root_height_m - gr.root_height_m) <= 0.03);
  row("knee angle, median (degrees)", gm.knee_angle_deg, gr.knee_angle_deg, 1, "-", false);
  row("jerk (m/s^3)", model.motion.jerk_mps3, real->motion.jerk_mps3, 0, "at most 1.5x real",
      model.motion.jerk_mps3 <= 1.5 * real->motion.jerk_mps3);
}

void print_report(const eval::Report& r) {
  fmt::print("eval   {} ({} checkpoint, step {}) on {}\n", r.model_run, r.checkpoint, r.step, r.corpus);
  fmt::print("primes");
  for (const eval::Prime& p : r.primes) fmt::print("  {} {}-{}", p.clip, p.begin, p.end);
  fmt::print(" (frames at {:g} fps)\n", r.fps);
  print_validation(r);
  print_motion(r);
  print_minutes(r);
  for (const std::string& n : r.notes) fmt::print("note: {}\n", n);
  print_realism(r);
  print_targets(r);
}

// ---------------------------------------------------------------- --duet

void print_duet(const eval::DuetReport& r) {
  fmt::print("eval --duet  {} on {}: held-out takes", r.model, r.corpus);
  for (const std::string& t : r.takes) fmt::print(" {}", t);
  fmt::print("\n  {:<34}", "");
  // "leader zeroed (baseline 1)" heads its column as "baseline 1".
  for (const eval::DuetMethod& m : r.methods) {
    const std::size_t open = m.name.find('(');
    fmt::print("{:>16}", open == std::string::npos ? m.name : m.name.substr(open + 1, m.name.size() - open - 2));
  }
  fmt::print("\n");
  const auto row = [&](const char* label, auto get, int decimals) {
    fmt::print("  {:<34}", label);
    for (const eval::DuetMethod& m : r.methods) fmt::print("{:>16}", figure(get(m), decimals));
    fmt::print("\n");
  };
  using M = const eval::DuetMethod&;
  row("couples measured", [](M m) { return static_cast<double>(m.couples); }, 0);
  row("root distance median (m)", [](M m) { return m.couple.root_distance_median; }, 2);
  row("root distance 5th pct (m)", [](M m) { return m.couple.root_distance_p5; }, 2);
  row("root distance 95th pct (m)", [](M m) { return m.couple.root_distance_p95; }, 2);
  row("speed coupling", [](M m) { return m.couple.velocity_coupling; }, 2);
  row("interpenetration (% of frames)", [](M m) { return 100 * m.couple.interpenetration; }, 1);
  row("closest joints median (m)", [](M m) { return m.couple.closest_joint_median; }, 2);
  row("hands: closest median (m)", [](M m) { return m.couple.hands_median; }, 2);
  row("hands: closest 5th pct (m)", [](M m) { return m.couple.hands_p5; }, 2);
  const std::string meet = fmt::format("hands meet, < {:g} cm (% of frames)", 100 * eval::kHandsMeet);
  row(meet.c_str(), [](M m) { return 100 * m.couple.hands_meet_fraction; }, 1);
  row("follower: rigid stretch (cm)", [](M m) { return 100 * m.follower.stretch_m; }, 1);
  row("follower: joint speed (m/s)", [](M m) { return m.follower.speed_mps; }, 2);
  row("follower: jerk (m/s^3)", [](M m) { return m.follower.jerk_mps3; }, 0);
  row("follower: foot skating (%)", [](M m) { return 100 * m.follower.skating; }, 1);
  row("follower: foot on its floor (%)", [](M m) { return 100 * m.follower.ground.on_floor_fraction; }, 1);
  row("follower: root above floor (m)", [](M m) { return m.follower.ground.root_height_m; }, 3);
  row("follower: knee angle (degrees)", [](M m) { return m.follower.ground.knee_angle_deg; }, 1);
  const auto accuracy = [](M m, int g) {
    if (!m.follower.classifier) return eval::Grounding::kNaN;
    return g < 0 ? m.follower.classifier->accuracy : m.follower.classifier->group_accuracy[g];
  };
  row("follower: classifier (0.5 chance)", [&](M m) { return accuracy(m, -1); }, 3);
  for (int g = 0; g < static_cast<int>(eval::kFeatureGroups); ++g)
    row(fmt::format("  {}", eval::feature_group_name(static_cast<eval::FeatureGroup>(g))).c_str(),
        [&](M m) { return accuracy(m, g); }, 3);
  fmt::print("targets (issue 16: the model's partners against real couples)\n");
  fmt::print("  {:<40}{:>10}{:>10}  {:<24}{}\n", "measure", "value", "limit", "target", "met");
  for (const eval::DuetTarget& t : eval::duet_targets(r))
    fmt::print("  {:<40}{:>10}{:>10}  {:<24}{}\n", t.measure, figure(t.value, 3), figure(t.limit, 3), t.bound,
               t.met ? "yes" : "NO");
}

void run_duet(const EvalArgs& a) {
  if (!a.paper.empty()) throw ParameterError("--paper: the paper's setup is a solo model; not with --duet");
  const eval::Settings& s = a.settings;
  // Every generation flag reaches the partners: the settings are chor eval's own.
  const eval::DuetSettings d{a.start_seconds, s.seconds, s.checkpoint, s.generation};
  std::optional<fs::path> zeroed;
  if (!a.baseline.empty()) zeroed = a.baseline;
  const eval::DuetReport report = eval::evaluate_duet(a.model, zeroed, a.corpus, d);
  print_duet(report);
  if (a.output.empty()) return;
  write_file_atomic(a.output, eval::to_json(report).dump(1) + "\n");
  fmt::print("wrote {}\n", a.output);
}

// ---------------------------------------------------------------- --vocabulary

void print_vocabulary_report(const eval::VocabularyReport& r) {
  fmt::print("eval --vocabulary  {} on {}: held-out takes", r.model, r.corpus);
  for (const std::string& t : r.takes) fmt::print(" {}", t);
  fmt::print("\n  held-out NLL/frame: own codes {:.3f}, shuffled {:.3f}, zero {:.3f}; {} of {} latent values active\n",
             r.nll_own, r.nll_shuffled, r.nll_zero, r.active_units, r.latent);
  const eval::Reconstruction& c = r.reconstruction;
  fmt::print("  reconstruction, {} phrases (root-relative mean joint error): composed {:.3f} m, nearest training "
             "phrase {:.3f} m, the phrase's mean pose {:.3f} m\n",
             c.phrases, c.composed_m, c.nearest_training_m, c.mean_pose_m);
  const eval::Stability& s = r.stability;
  fmt::print("  symbols kept: under a {:g} s shift {:.1f}% of {} phrases; mirrored {:.1f}% of {} phrases ({} of {} "
             "symbols paired with a mirror)\n",
             r.settings.shift_seconds, 100 * s.shift_kept, s.shift_phrases, 100 * s.mirror_kept, s.mirror_phrases,
             s.mirror_pairs, r.symbols);
  fmt::print("  retrieval ({} nearest): same take {:.1f}% (chance {:.1f}%), held-out same style {:.1f}% (chance "
             "{:.1f}%)\n",
             r.settings.neighbours, 100 * r.retrieval.same_take, 100 * r.retrieval.same_take_chance,
             100 * r.retrieval.same_style, 100 * r.retrieval.same_style_chance);
  fmt::print("  styles ({}): purity {:.3f}, NMI {:.3f}; held-out style from symbol {:.1f}% (most frequent style "
             "{:.1f}%)\n",
             fmt::join(r.styles.styles, ", "), r.styles.purity, r.styles.nmi, 100 * r.styles.held_out_accuracy,
             100 * r.styles.majority_baseline);
  fmt::print("  composed take          pose own/other     spread own/other   speed own/other               "
             "a recorded take of its style\n");
  for (const eval::TakeMatch& m : r.matches)
    fmt::print("  {:<20} {:>8.3f} {:>8.3f}  {:>8.3f} {:>8.3f}  {:>8.3f} {:>8.3f}  {:<12}  {}\n", m.take, m.pose_own,
               m.pose_other, m.spread_own, m.spread_other, m.speed_own, m.speed_other,
               m.nearer() ? "nearer" : "NOT nearer",
               !m.recorded_nearer ? "(none)" : *m.recorded_nearer ? "nearer" : "NOT nearer");
  fmt::print("  targets\n");
  for (const eval::VocabularyTarget& t : eval::vocabulary_targets(r))
    fmt::print("  {:<52}{:>10}  {:<10}{}\n", t.measure, figure(t.value, 3), t.bound, t.met ? "yes" : "NO");
}

void run_vocabulary(const EvalArgs& a) {
  if (!a.paper.empty() || !a.baseline.empty())
    throw ParameterError("--paper and --baseline compare solo models; not with --vocabulary");
  eval::VocabularyEvalSettings v;
  v.checkpoint = a.settings.checkpoint;
  v.generation = a.settings.generation;
  v.max_seconds = a.settings.seconds;
  const eval::VocabularyReport report = eval::evaluate_vocabulary(a.model, a.corpus, v);
  print_vocabulary_report(report);
  if (a.output.empty()) return;
  write_file_atomic(a.output, eval::to_json(report).dump(1) + "\n");
  fmt::print("wrote {}\n", a.output);
}

void run_eval(const EvalArgs& a) {
  if (a.duet && a.vocabulary) throw ParameterError("--duet and --vocabulary: one of them");
  if (a.duet) return run_duet(a);
  if (a.vocabulary) return run_vocabulary(a);
  if (model::load_run(a.model, a.settings.checkpoint).partner)
    throw ParameterError(fmt::format("--model: {} is a partner model: measure it on a couple corpus with --duet", a.model));
  eval::Inputs in{a.model, a.corpus, std::nullopt, std::nullopt};
  if (!a.baseline.empty()) in.baseline = a.baseline;
  if (!a.paper.empty()) in.paper = a.paper;
  const eval::Report report = eval::evaluate(in, a.settings, [&](const std::string& line) {
    if (!a.quiet) fmt::print(stderr, "{}\n", line);
  });
  print_report(report);
  if (a.output.empty()) return;
  const fs::path out(a.output);
  if (out.has_parent_path()) fs::create_directories(out.parent_path());
  write_file_atomic(out, eval::to_json(report).dump(1) + "\n");
  fmt::print("wrote {}\n", a.output);
}

}  // namespace

void add_eval_command(CLI::App& app) {
  auto a = std::make_shared<EvalArgs>();
  eval::Settings& s = a->settings;
  CLI::App* cmd =
      app.add_subcommand("eval", "Measure a trained run's dance beside its baselines and real held-out dance");
  cmd->add_option("--model", a->model, "Run folder (from chor train)")->required();
  cmd->add_option("--corpus", a->corpus, "Corpus folder: its validation clips give the primes and the real dance")
      ->required();
  cmd->add_option("--baseline", a->baseline, "Run folder of the MSE-LSTM baseline (chor train --loss mse)");
  cmd->add_option("--paper", a->paper,
                  "Run folder of the paper's plain setup (an MDN trained in world coordinates), sampled unbiased "
                  "(no --rigid, --hold-bones or sampling controls)");
  cmd->add_option("--checkpoint", s.checkpoint, "best (lowest validation NLL) or latest")->capture_default_str();
  cmd->add_option("--primes", s.primes, "Primes taken from the validation clips")->capture_default_str();
  cmd->add_option("--prime-seconds", s.prime_seconds, "Length of each prime")->capture_default_str();
  cmd->add_option("--seconds", s.seconds, "Seconds generated after each prime")->capture_default_str();
  // The MDN model and the MSE LSTM sample as chor generate does (constant velocity is not sampled).
  add_settings_options(cmd, s.generation,
                       {"Continuations of each prime (with --duet: partners for each held-out leader)",
                        "Seed of the sampling (prime i, with --duet take i, draws with seed + i)", "With --duet"});
  cmd->add_option("-o,--output", a->output, "JSON file to write the report to");
  cmd->add_flag("-q,--quiet", a->quiet, "No progress lines on stderr");
  cmd->add_flag("--duet", a->duet,
                "A partner model (chor train --partner) on a couple corpus: each held-out take's leader given, the "
                "couple's figures and the follower's beside real couples, --baseline (a partner run trained with "
                "--leader-input zeroed: baseline 1) and real followers shuffled across the takes (baseline 2); "
                "--seconds is the most of each take measured");
  cmd->add_flag("--vocabulary", a->vocabulary,
                "A movement vocabulary (chor train --vocabulary) on the corpus's held-out takes: each notated and "
                "danced back from its score, the reconstruction beside the nearest training phrase and the mean "
                "pose, symbols kept under a 0.1 s shift and mirroring, retrieval, styles; --seconds is the most of "
                "each take measured");
  cmd->add_option("--start-seconds", a->start_seconds,
                  "With --duet: seconds of the real follower the partner starts from")
      ->capture_default_str();
  cmd->callback([a] { run_eval(*a); });
}

}  // namespace chor::cli
