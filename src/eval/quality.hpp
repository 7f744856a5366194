// The quality benchmark (issue 13): does a long generation stay dance for
// every minute of it? Each minute of a method's clips is measured on its own
// (the same measures as the whole, metrics.hpp and distribution.hpp), and
// each measure is held to a target set against real held-out dance:
//
// | measure           | target                                   |
// |-------------------|------------------------------------------|
// | rigid stretch     | at most 2x real                          |
// | mean joint speed  | within [0.7x, 1.5x] real                 |
// | frozen seconds    | none                                     |
// | jerk              | at most 2x real                          |
// | foot skating      | at most 1.5x real                        |
// | novelty           | at least real's                          |
// | FID_k, FID_g      | below the MSE LSTM's and the paper's     |
//
// A target is met when the whole generation and every minute of it meet it:
// a model that holds for nine minutes and freezes in the tenth fails. Real
// held-out dance is one figure (its clips are a minute or a few long), so
// every minute is held to the same level. The FID targets compare a minute
// with the same minute of the other method (both drift, or neither).
// Pure functions; no I/O.
#pragma once
#include <cstddef>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "eval/distribution.hpp"
#include "eval/metrics.hpp"

namespace chor::eval {

// The figures a target looks at, for one set of frames (a minute, or all of them).
struct QualityFigures {
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  double stretch_cm = kNaN;        // rigid stretch, mean |distance - reference| over the rigid pairs
  double speed_mps = kNaN;         // mean joint speed
  double frozen_fraction = kNaN;   // 1-s windows below the freeze threshold
  double frozen_s = kNaN;          // how many of them (seconds, all clips together)
  double jerk_mps3 = kNaN;         // mean third-difference magnitude
  double skating_fraction = kNaN;  // frame steps with a planted foot sliding
  double novelty_m = kNaN;         // mean distance of a 1-s window to the nearest training window
  double fid_k = kNaN, fid_g = kNaN;  // NaN without the SMPL map or with under two windows
};

struct MinuteFigures {
  int minute = 1;        // 1-based: minute 1 is the first 60 s of each clip
  double seconds = 0;    // of motion in it, all clips together
  std::size_t clips = 0;    // that reach into it
  std::size_t windows = 0;  // feature windows (FID) inside it
  QualityFigures figures;
};

// What a minute is measured against: the eval's reference, taken from the
// training frames (evaluate.hpp's Reference holds them). Not owned.
struct MinuteReference {
  const RigidPairs& rigid;
  double freeze_below_mps;
  const FootContact& feet;
  const NoveltyIndex& novelty;
  const DistributionReference* distribution;  // null: no FID
};

// The figures of a set of clips, measured as chor eval measures a method.
QualityFigures quality_figures(const ClipSet& clips, const MinuteReference& reference);

// Minute k holds frames [k * minute, (k + 1) * minute) of every clip (the
// clips start together after their primes); its figures are over those frames
// of all clips, its FID over the feature windows that fit inside them. A
// minute is reported when some clip holds at least 1 s of it (a last, partial
// minute counts with the frames it has).
std::vector<MinuteFigures> over_minutes(const ClipSet& clips, const MinuteReference& reference,
                                        double minute_s = 60);

// ---------------------------------------------------------------- targets

// An interval a value must lie in; NaN ends are open. `strict`: the ends
// themselves fail ("beat the baseline" is below it, not equal).
struct Bound {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool strict = false;
  bool holds(double value) const;  // false for NaN
  // How far outside, relative to the end it crosses (0 inside; +inf for NaN): ranks the worst minute.
  double excess(double value) const;
};

// A method's figures over all its frames and per minute.
struct MethodQuality {
  std::string key, label;
  QualityFigures overall;
  std::vector<MinuteFigures> minutes;
};

struct TargetCheck {
  std::string measure;  // the over_minutes field: "stretch_cm", ..., "fid_k"
  std::string label;    // "rigid-body stretch"
  std::string rule;     // "at most 2x real"
  std::string against;  // "real", "mse_baseline", "paper"
  bool measured = true;  // false: the comparison is missing (note says why)
  std::string note;
  double value = QualityFigures::kNaN;      // the method's overall figure
  double reference = QualityFigures::kNaN;  // real's figure, or the other method's overall one
  Bound bound;                              // what the overall figure must lie in
  bool overall_met = false;
  std::size_t minutes = 0, minutes_met = 0;
  int worst_minute = 0;  // 0: no minutes
  double worst_value = QualityFigures::kNaN;
  double worst_bound_lo = QualityFigures::kNaN, worst_bound_hi = QualityFigures::kNaN;
  bool met = false;  // overall and every minute
};

// Every target of the table above for `model`, against real's figures, and
// for the FIDs against `mse` and `paper` (null: "not measured").
std::vector<TargetCheck> quality_targets(const MethodQuality& model, const QualityFigures& real,
                                         const MethodQuality* mse, const MethodQuality* paper);

// {"minute", "seconds", "clips", "windows", "stretch_cm", ...}; NaN as null.
nlohmann::json to_json(const MinuteFigures& minute);
nlohmann::json to_json(const TargetCheck& target);

}  // namespace chor::eval
