// Measures of movement, for telling dance from drift: is it anatomically
// feasible (bone lengths), does it keep moving (energy), is it smooth (jerk),
// do planted feet stay put (foot skating), do variations of one phrase differ
// (diversity), and is it new or a copy of the training data (novelty).
// Pure functions on clips (positions in metres, Y up); no I/O.
#pragma once
#include <cstddef>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "motion/clip.hpp"
#include "motion/corpus.hpp"
#include "motion/foot_plant.hpp"

namespace chor::eval {

// Clips measured together (one method's generated dance, the real held-out
// dance), all on one skeleton and rate; not owned.
struct ClipSet {
  std::vector<const Clip*> clips;
  ClipSet() = default;
  ClipSet(const std::vector<Clip>& all);  // NOLINT: a vector of clips is a set of clips
  // The clips of one split of a corpus.
  ClipSet(const Corpus& corpus, Split split);
  bool empty() const { return clips.empty(); }
  std::size_t frames() const;
};

// Frames in a window of `seconds` at the clip's rate (at least one).
std::size_t window_frames(double fps, double seconds);

// q in [0, 1] of `values` (linear between order statistics); NaN when empty.
double percentile(std::vector<double> values, double q);
// The mean of `values`; NaN when empty.
double mean_value(const std::vector<double>& values);

// ---------------------------------------------------------------- bone lengths and rigid distances

// Bones shorter than this (m) count in the cm figures but not in the percent
// ones: a Kinect thumb is a few cm, and a few mm of noise is not a 50 % stretch.
constexpr double kMinBoneForPercent = 0.01;

// Two joints (a, b) whose distance is measured: a bone (parent, child) or any other pair.
using JointPair = std::pair<int, int>;

// Per pair: the median distance over the clips' frames (at most max_frames of
// them, evenly spread, so that a large corpus costs bounded memory).
std::vector<double> reference_distances(const ClipSet& clips, const std::vector<JointPair>& pairs,
                                        std::size_t max_frames = 50000);
// reference_distances over skeleton.bones().
std::vector<double> reference_bone_lengths(const ClipSet& clips, std::size_t max_frames = 50000);

struct DistanceDeviation {
  double mean_m = 0;        // mean over frames and pairs of |distance - reference|
  double mean_percent = 0;  // the same relative to the reference, pairs of kMinBoneForPercent or more
  double p95_m = 0;         // 95th percentile over frames and pairs
  double window_s = 0;
  std::vector<double> over_time_m;  // mean_m per window of window_s (clips that reach it)
};
using BoneDeviation = DistanceDeviation;
DistanceDeviation distance_deviation(const ClipSet& clips, const std::vector<JointPair>& pairs,
                                     const std::vector<double>& reference, double window_s = 10);
// distance_deviation over skeleton.bones().
BoneDeviation bone_deviation(const ClipSet& clips, const std::vector<double>& reference, double window_s = 10);

// Rigid-body stretch: beyond the bones, real dance keeps some other distances
// fixed too: across the pelvis (HipLeft-HipRight, SpineBase's children) and
// the shoulder girdle (ShoulderLeft-ShoulderRight, Neck-Shoulder). Generated
// dance that keeps every bone but splays the hips shows only here.
//
// Candidates, from the tree alone: bones, siblings (two children of one
// joint) and joint-grandparent pairs. A candidate is rigid when its distance
// spreads little over the reference (training) frames: std / median at most
// kRigidSpread. Measured on the CMU corpus (salsa, indian, martial retargeted
// to Kinect25 at 30 fps, 35 training clips): of Kinect25's 53 candidates, 41
// spread 0.15-2.2 % (the bones, HipLeft-HipRight 1.1 %, SpineMid-Hip 0.2 %,
// ShoulderLeft-ShoulderRight 1.1 %, Neck-Shoulder 0.9 %, the hands' pairs),
// and the other 12 5.1 % or more, all across a joint that bends: Knee-Foot
// 5.1 %, SpineBase-Knee 5.8-6.5 %, SpineShoulder-Elbow 7.5 %, Hip-Ankle 10 %,
// Shoulder-Wrist 25-28 %, and the bone Neck-Head, 8.4 % (Kinect's Head is
// the eyes' midpoint, which turns about the CMU neck). 3.5 % is the middle of
// the gap; the 5 % first proposed would sit 0.1 % under Knee-Foot.
constexpr double kRigidSpread = 0.035;

// Bones first (in skeleton.bones() order), then siblings, then grandparents; no pair twice.
std::vector<JointPair> rigid_candidates(const Skeleton& skeleton);

struct RigidPairs {
  std::vector<JointPair> pairs;
  std::vector<double> length_m;  // per pair: the median over the reference frames
  std::vector<double> spread;    // per pair: std / median over the reference frames
};
// The candidates whose spread is at most max_spread.
RigidPairs rigid_pairs(const ClipSet& reference, double max_spread = kRigidSpread, std::size_t max_frames = 50000);

// ---------------------------------------------------------------- energy and jerk

// Mean joint speed (m/s) over every frame step of the clips.
double mean_joint_speed(const ClipSet& clips);

struct Energy {
  double mean_mps = 0;         // mean joint speed
  double min_window_mps = 0;   // the stillest window
  double frozen_fraction = 0;  // windows whose mean joint speed is below the freeze threshold
  double freeze_below_mps = 0;
  double window_s = 0;
  std::size_t windows = 0;
  std::vector<double> over_time_mps;  // per window, the mean over the clips that reach it
};
// Windows of window_s (whole ones only: a clip shorter than a window has none).
Energy motion_energy(const ClipSet& clips, double freeze_below_mps, double window_s = 1);

// Mean magnitude of the third time derivative of joint positions (m/s^3).
double mean_jerk(const ClipSet& clips);

// ---------------------------------------------------------------- foot skating


struct FootContact {
  std::vector<int> joints;
  std::vector<double> floor_m;  // per joint: its height when planted
  // A joint this close above (or below) its floor height is on the floor: on
  // the CMU salsa a foot joint stands a median 4-5 cm above its floor height,
  // and within 2 cm about half the time.
  double margin_m = 0.02;
  double slide_mps = 0.5;  // horizontal speed above which a planted joint skates (the salsa: 4-5 % of frames)
};
// Each foot joint's planted height: the 5th percentile of its height (Y)
// over the clips' frames (at most max_frames, evenly spread).
FootContact floor_contact(const ClipSet& clips, const std::vector<int>& joints, std::size_t max_frames = 50000);

struct FootSkating {
  double fraction = 0;          // frame steps in which a foot joint on the floor slides faster than slide_mps
  double contact_fraction = 0;  // frame steps in which a foot joint is on the floor
};
FootSkating foot_skating(const ClipSet& clips, const FootContact& contact);

// ---------------------------------------------------------------- diversity

struct Diversity {
  double mean_m = 0;  // mean distance of a joint between two clips of one group at the same frame
  double window_s = 0;
  std::size_t pairs = 0;
  std::vector<double> over_time_m;  // per window, over the pairs that reach it
};
// Over every pair of clips within each group (the variations of one prime),
// frame by frame up to the shorter clip. No pairs: nullopt.
std::optional<Diversity> diversity(const std::vector<ClipSet>& groups, double window_s = 10);

// ---------------------------------------------------------------- novelty

// Windows compared as root-relative poses (each frame minus its root joint,
// so that where on the floor it is does not count), every `frame_step`-th
// frame of a window of window_s.
struct NoveltyOptions {
  double window_s = 1;
  std::size_t frame_step = 5;
  std::size_t max_reference = 4000;  // training windows searched (start stride grows to fit)
  std::size_t reference_stride = 5;  // frames between training window starts, at the least
  std::size_t max_queries = 300;     // query windows, evenly spread over the set's
};

// The training windows, ready to be searched.
struct NoveltyIndex {
  NoveltyOptions options;
  std::size_t window = 0, values = 0;  // frames a window spans; floats a window holds
  std::vector<float> windows;          // [count, values]
  std::size_t count() const { return values ? windows.size() / values : 0; }
};
NoveltyIndex novelty_index(const ClipSet& training, const NoveltyOptions& options = {});

struct Novelty {
  double mean_m = 0;  // mean over query windows of the distance to the nearest training window
  double min_m = 0;   // the nearest any query window comes: 0 for a copy
  double median_m = 0;
  std::size_t queries = 0;
};
// Distance: RMS over the window's frames and joints of the joint's distance (m).
// Non-overlapping query windows of the clips; nullopt when none fits.
std::optional<Novelty> novelty(const ClipSet& clips, const NoveltyIndex& index);

}  // namespace chor::eval
