// A classifier two-sample test (issue 30): can a simple classifier tell two
// sets of dance apart? Each set is cut into windows (2 s, every 1 s), each
// window becomes features (below), and an L2-regularized logistic regression
// on standardized features is cross-validated over k folds (5). Accuracy 0.5
// is chance: the sets look alike to it; 1.0 is told apart every time. It is
// seeded (the same sets and seed give the same figure), balanced (as many
// windows of each set: the larger is subsampled with the seed) and run on
// every feature group alone as well as on all of them, so a reader sees what
// gives generated dance away.
//
// Features of a window (positions in metres, Y up):
// | group        | features                                                        |
// |--------------|-----------------------------------------------------------------|
// | pose         | per joint and axis, the mean and std of its position minus the   |
// |              | root's (root-relative: where on the floor and how high do not    |
// |              | count; facing does)                                              |
// | speed        | per joint, the mean and std of \|x_t - x_{t-1}\| fps                |
// | acceleration | per joint, the mean and std of the second difference's magnitude |
// |              | times fps^2                                                      |
// | jerk         | per joint, the mean and std of the third difference's, x fps^3   |
// | root path    | the root's height (Y) mean and std, its horizontal speed mean    |
// |              | and std, and the turning: the mean and std of \|yaw rate\| of    |
// |              | the hips' line (where the skeleton has hips), and the lowest foot|
// |              | joint's height: its least over the window and its mean (where    |
// |              | the feet come down to)                                           |
// Pure functions; no I/O.
#pragma once
#include <array>
#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "eval/metrics.hpp"

namespace chor::eval {

enum class FeatureGroup { Pose, Speed, Acceleration, Jerk, RootPath };
constexpr std::size_t kFeatureGroups = 5;
// "pose", "speed", "acceleration", "jerk", "root_path" (the JSON's keys).
const char* feature_group_name(FeatureGroup g);

struct ClassifierOptions {
  double window_s = 2;
  double hop_s = 1;          // between window starts
  int folds = 5;
  std::uint64_t seed = 1;    // the subsampling and the folds
  double l2 = 0.1;           // the penalty (l2 / 2) |w|^2 on the mean log loss; the bias is free
  int iterations = 300;      // of accelerated gradient descent
  std::size_t max_windows = 1000;  // of each set, at the most (subsampled with the seed)
};

// The windows' features, row by row, and which columns each group holds.
struct ClassifierWindows {
  std::size_t dims = 0;
  std::vector<double> rows;  // [windows, dims]
  std::array<std::vector<std::size_t>, kFeatureGroups> groups;  // column indices of each group
  std::size_t windows() const { return dims ? rows.size() / dims : 0; }
};
// Every window of window_s starting every hop_s in each clip (a clip shorter
// than a window gives none); all clips on one skeleton and rate.
ClassifierWindows classifier_windows(const ClipSet& clips, const ClassifierOptions& options = {});

// k-fold cross-validated accuracy of logistic regression on rows x (n, d),
// labels y (0 or 1), the folds stratified and shuffled with the seed; only
// `columns` of x are read. Standardized with each training fold's mean and
// std (a column constant in it is left out). std::invalid_argument without
// rows of both labels.
double cross_validated_accuracy(const std::vector<double>& x, std::size_t dims, const std::vector<int>& y,
                                const std::vector<std::size_t>& columns, const ClassifierOptions& options = {});

struct TwoSampleTest {
  std::size_t windows_a = 0, windows_b = 0;  // each set's windows
  std::size_t windows = 0;                   // used of each (the balanced count)
  double accuracy = 0;                       // all groups together
  std::array<double, kFeatureGroups> group_accuracy{};
};
// Set a against set b. nullopt when either has fewer windows than folds.
std::optional<TwoSampleTest> two_sample_test(const ClipSet& a, const ClipSet& b,
                                             const ClassifierOptions& options = {});

// {"windows", "windows_a", "windows_b", "accuracy", "groups": {"pose", ..., "root_path"}}; NaN as null.
nlohmann::json to_json(const TwoSampleTest& test);
// {"window_s", "hop_s", "folds", "seed", "l2", "iterations", "max_windows"}.
nlohmann::json to_json(const ClassifierOptions& options);

}  // namespace chor::eval
