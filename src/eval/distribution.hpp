// Distribution measures: taken as many short windows, does a method's dance
// look like the training dance taken the same way? These are the figures the
// music-to-dance papers report, computed the way they compute them, on the
// windows of a chor eval:
//
// - FID_k and FID_g (AIST++: Li et al. 2021, "AI Choreographer", with the
//   features of the fairmotion library): the Fréchet distance (frechet.hpp)
//   between Gaussians fitted to the feature vectors of the method's windows
//   and of the reference (training) windows, each feature first normalized by
//   the reference's mean and std. Lower is closer to real dance.
//   * kinetic (k), 72 values: per SMPL joint, over the window's frames, the
//     mean squared horizontal (XZ) speed, the mean squared vertical (Y)
//     speed, and the mean acceleration magnitude, each velocity and
//     acceleration the mean of the finite differences within +-2 frames
//     (fairmotion's sliding window).
//   * geometric (g), 32 values: per frame, Müller et al. (2005)-style boolean
//     relations between joints (a hand ahead of the chest plane, a knee bent
//     past 70 degrees, an ankle lifted 1.2 humerus lengths above the lowest
//     joint, a wrist moving fast, ...), the 32 that AIST++ lists, averaged
//     over the window's frames: the share of frames each holds in.
//     Thresholds are in AIST++'s fixed SMPL lengths (humerus 0.257 m,
//     shoulder width 0.391 m, hip width 0.119 m), not the dancer's.
// - Div_k and Div_g: the mean Euclidean distance between two of the method's
//   normalized feature vectors, over every pair of its windows. Real dance's
//   level is the reference's own (training windows against each other).
// - PFC, EDGE's Physical Foot Contact score (Tseng et al. 2023): a root that
//   accelerates (up, or sideways) needs a foot that is planted. Per frame, the
//   pelvis's acceleration magnitude (its downward part clamped to 0: falling
//   needs no support) divided by its largest value in the window, times the
//   horizontal speed of the left foot times that of the right (each foot the
//   slower of its ankle and toe, in metres per 1/30 s, EDGE's frame), averaged
//   over the window's frames, times 10^4, and averaged over windows. 0 when
//   either foot is still while the root accelerates; lower is better. A
//   window whose root never accelerates above 0.01 m/s^2 (float rounding)
//   scores 0.
//
// Joints. Both feature sets are on the 24 SMPL joints AIST++ measures. They
// are made from the Kinect v2 joints, which any skeleton holding these names
// can give (kinect25_skeleton(), the canonical one, does): see kSmplFromKinect
// in distribution.cpp for the map, summarized here:
//   pelvis = SpineBase, spine1 = SpineMid, spine2 = midpoint SpineMid-
//   SpineShoulder (no Kinect equivalent), spine3 = SpineShoulder, neck = Neck,
//   head = Head, hips/knees/ankles = Hip/Knee/Ankle Left/Right, feet (toes) =
//   FootLeft/Right, collars = midpoint SpineShoulder-ShoulderLeft/Right
//   (no Kinect equivalent), shoulders/elbows/wrists = Shoulder/Elbow/Wrist
//   Left/Right, hands = HandLeft/Right.
// smpl_map() names the joints a skeleton lacks; chor eval then leaves these
// measures out with a note.
//
// Windows. 5 s windows (EDGE's evaluation clips are 5 s) starting every
// 2.5 s. A 60-s generated clip gives 23 of them; 3 primes x 3 variations, 207.
//
// Sample size. With 72 kinetic dimensions, a covariance from ~100-200
// windows (overlapping ones, which are not independent) is noisy: FID has a
// positive bias that shrinks with more windows, and two halves of the same
// real dance do not score 0. Measured on the CMU corpus (345 training
// windows): n windows drawn from the training windows themselves score
// FID_k 47 +- 22 at n = 10, 26 at 20, 16 at 40, 5.6 at 80 (FID_g 20, 11,
// 5.7, 2.6); two halves of the training clips 30 and 5.8. So under ~100
// windows FID mostly measures the count. chor eval reports that floor
// (reference fid_k/fid_g between two halves of the training clips) and each
// method's window count; compare FIDs only at similar counts, and well above
// the floor. The README's chor eval section gives the whole measurement.
#pragma once
#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "eval/frechet.hpp"
#include "eval/metrics.hpp"

namespace chor::eval {

// ---------------------------------------------------------------- SMPL joints from Kinect joints

constexpr std::size_t kSmplJoints = 24;
// AIST++'s SMPL joint order and names.
extern const std::array<const char*, kSmplJoints> kSmplJointNames;

// The Kinect joint names SMPL joint s is made of: one, or the two whose midpoint it is.
std::vector<std::string> smpl_source_names(std::size_t s);

// Per SMPL joint, the skeleton's joints whose mean it is (one, or two).
struct SmplMap {
  std::array<std::array<int, 2>, kSmplJoints> sources{};  // the same index twice for a single joint
};
// Throws InputError(file, 0, "skeleton", ...) naming the Kinect joints the
// skeleton lacks.
SmplMap smpl_map(const Skeleton& skeleton, const std::string& file);

// Frames [begin, end) of the clip on the SMPL joints: [frames, 24, 3] metres, Y up.
std::vector<double> to_smpl(const Clip& clip, const SmplMap& map, std::size_t begin, std::size_t end);

// ---------------------------------------------------------------- features of one window

constexpr std::size_t kKineticFeatures = 3 * kSmplJoints;  // per joint: horizontal, vertical, acceleration
constexpr std::size_t kGeometricFeatures = 32;

// smpl: [frames, 24, 3] at fps; at least 3 frames (std::invalid_argument otherwise).
std::vector<double> kinetic_features(const std::vector<double>& smpl, double fps);
std::vector<double> geometric_features(const std::vector<double>& smpl, double fps);
// EDGE's PFC of one window, before the 10^4 (see above).
double foot_contact_score(const std::vector<double>& smpl, double fps);

// ---------------------------------------------------------------- windows and scores

struct WindowOptions {
  double window_s = 5;
  double hop_s = 2.5;
};

struct WindowFeatures {
  Samples kinetic{kKineticFeatures}, geometric{kGeometricFeatures};
  std::vector<double> pfc;  // per window
  std::size_t count() const { return pfc.size(); }
};
// Every window of the clips (a clip shorter than one window gives none).
WindowFeatures window_features(const ClipSet& clips, const SmplMap& map, const WindowOptions& options = {});

// Each feature's mean and std over the reference windows. The std is the
// population one (numpy's std, as AIST++), floored at kMinFeatureStd: a
// geometric relation that never holds in the training windows has std 0,
// and one window in which it held for a few frames would otherwise weigh
// without bound. 0.01 is 1 % of a window's frames for a geometric feature,
// and below real dance's smallest spread of a kinetic one (0.056-2.7 on the
// CMU corpus, so no kinetic feature is floored there; 5 of the 32 geometric
// ones are, relations that hold in under 0.1 % of its frames).
constexpr double kMinFeatureStd = 0.01;
struct FeatureScale {
  std::vector<double> mean, std;
};
FeatureScale feature_scale(const Samples& reference);
Samples normalized(const Samples& samples, const FeatureScale& scale);

// Mean Euclidean distance over every pair of the samples; NaN with fewer than two.
double mean_pairwise_distance(const Samples& samples);

// What methods are held to: the training windows' features.
struct DistributionReference {
  SmplMap map;
  WindowOptions options;
  std::size_t windows = 0;
  FeatureScale kinetic_scale, geometric_scale;
  Gaussian kinetic, geometric;  // fitted to the normalized training windows
  double div_k = 0, div_g = 0;  // of the training windows
  double pfc = 0;
  // The noise floor: FID between the windows of the even-numbered and the
  // odd-numbered training clips (other takes, the same dancers), both
  // normalized as every method is. NaN when a half has under two windows.
  double halves_fid_k = 0, halves_fid_g = 0;
  std::size_t halves_windows[2] = {0, 0};
};
// Throws InputError(file, 0, "clips", ...) when the training clips hold
// fewer than two windows.
DistributionReference distribution_reference(const ClipSet& training, const SmplMap& map, const std::string& file,
                                             const WindowOptions& options = {});

struct Distribution {
  std::size_t windows = 0;
  double fid_k = 0, fid_g = 0;  // NaN with fewer than two windows (no covariance)
  double div_k = 0, div_g = 0;  // NaN with fewer than two windows
  double pfc = 0;
};
// nullopt when no window of the clips fits.
std::optional<Distribution> distribution(const ClipSet& clips, const DistributionReference& reference);
// The same from features already taken (for sample-size studies).
std::optional<Distribution> distribution(const WindowFeatures& features, const DistributionReference& reference);

}  // namespace chor::eval
