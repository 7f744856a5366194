#include "eval/distribution.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "common/errors.hpp"

namespace chor::eval {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// SMPL joint indices (AIST++'s order).
// clang-format off
enum Smpl : int {
  kRoot, kLHip, kRHip, kBelly, kLKnee, kRKnee, kSpine, kLAnkle, kRAnkle, kChest, kLToes, kRToes,
  kNeck, kLInShoulder, kRInShoulder, kHead, kLShoulder, kRShoulder, kLElbow, kRElbow, kLWrist, kRWrist,
  kLHand, kRHand
};
// clang-format on

// Per SMPL joint, the Kinect joint it is, or the two whose midpoint it is.
// Where Kinect has no joint (spine2 between the navel and the chest, the
// collars between the spine and each shoulder), the midpoint stands in.
struct Source {
  const char* a;
  const char* b;  // null: a alone
};
constexpr std::array<Source, kSmplJoints> kSmplFromKinect = {{
    {"SpineBase", nullptr},              // pelvis (root)
    {"HipLeft", nullptr},                // left_hip
    {"HipRight", nullptr},               // right_hip
    {"SpineMid", nullptr},               // spine1 (belly)
    {"KneeLeft", nullptr},               // left_knee
    {"KneeRight", nullptr},              // right_knee
    {"SpineMid", "SpineShoulder"},       // spine2
    {"AnkleLeft", nullptr},              // left_ankle
    {"AnkleRight", nullptr},             // right_ankle
    {"SpineShoulder", nullptr},          // spine3 (chest)
    {"FootLeft", nullptr},               // left_foot (toes)
    {"FootRight", nullptr},              // right_foot
    {"Neck", nullptr},                   // neck
    {"SpineShoulder", "ShoulderLeft"},   // left_collar
    {"SpineShoulder", "ShoulderRight"},  // right_collar
    {"Head", nullptr},                   // head
    {"ShoulderLeft", nullptr},           // left_shoulder
    {"ShoulderRight", nullptr},          // right_shoulder
    {"ElbowLeft", nullptr},              // left_elbow
    {"ElbowRight", nullptr},             // right_elbow
    {"WristLeft", nullptr},              // left_wrist
    {"WristRight", nullptr},             // right_wrist
    {"HandLeft", nullptr},               // left_hand
    {"HandRight", nullptr},              // right_hand
}};

using P3 = std::array<double, 3>;

P3 sub(const P3& a, const P3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
double dot(const P3& a, const P3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
double norm(const P3& a) { return std::sqrt(dot(a, a)); }
P3 cross(const P3& a, const P3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}

// One window's SMPL frames: [frames, 24, 3].
class SmplFrames {
 public:
  SmplFrames(const std::vector<double>& p, double fps) : p_(p), fps_(fps) {
    if (p.size() % (kSmplJoints * 3) != 0) throw std::invalid_argument("SMPL frames: not [frames, 24, 3]");
    if (frames() < 3) throw std::invalid_argument("SMPL features: a window needs 3 frames or more");
    if (!(fps > 0)) throw std::invalid_argument("SMPL features: fps must be above 0");
  }
  std::size_t frames() const { return p_.size() / (kSmplJoints * 3); }
  double fps() const { return fps_; }
  P3 at(std::size_t t, int j) const {
    const double* q = p_.data() + (t * kSmplJoints + static_cast<std::size_t>(j)) * 3;
    return {q[0], q[1], q[2]};
  }

 private:
  const std::vector<double>& p_;
  double fps_;
};

}  // namespace

const std::array<const char*, kSmplJoints> kSmplJointNames = {
    "pelvis",     "left_hip",    "right_hip",    "spine1",      "left_knee",     "right_knee",
    "spine2",     "left_ankle",  "right_ankle",  "spine3",      "left_foot",     "right_foot",
    "neck",       "left_collar", "right_collar", "head",        "left_shoulder", "right_shoulder",
    "left_elbow", "right_elbow", "left_wrist",   "right_wrist", "left_hand",     "right_hand"};

std::vector<std::string> smpl_source_names(std::size_t s) {
  const Source& src = kSmplFromKinect.at(s);
  return src.b ? std::vector<std::string>{src.a, src.b} : std::vector<std::string>{src.a};
}

SmplMap smpl_map(const Skeleton& skeleton, const std::string& file) {
  SmplMap m;
  std::vector<std::string> missing;
  auto index = [&](const char* name) {
    const auto j = skeleton.find(name);
    if (!j && std::find(missing.begin(), missing.end(), name) == missing.end()) missing.emplace_back(name);
    return j ? static_cast<int>(*j) : -1;
  };
  for (std::size_t s = 0; s < kSmplJoints; ++s) {
    const int a = index(kSmplFromKinect[s].a);
    m.sources[s] = {a, kSmplFromKinect[s].b ? index(kSmplFromKinect[s].b) : a};
  }
  if (!missing.empty())
    throw InputError(file, 0, "skeleton",
                     fmt::format("has no {}: the SMPL joints of FID_k, FID_g, Div and PFC are made from these "
                                 "Kinect v2 joints",
                                 fmt::join(missing, ", ")));
  return m;
}

std::vector<double> to_smpl(const Clip& clip, const SmplMap& map, std::size_t begin, std::size_t end) {
  if (begin > end || end > clip.frames()) throw std::invalid_argument("to_smpl: frames out of range");
  std::vector<double> out;
  out.reserve((end - begin) * kSmplJoints * 3);
  for (std::size_t t = begin; t < end; ++t) {
    const float* f = clip.frame(t);
    for (const auto& [a, b] : map.sources)
      for (int k = 0; k < 3; ++k) out.push_back(0.5 * (static_cast<double>(f[a * 3 + k]) + f[b * 3 + k]));
  }
  return out;
}

// ---------------------------------------------------------------- kinetic features

namespace {

// fairmotion's sliding window: the mean velocity over the steps that end at
// frames i-2 .. i+2 (those inside the window).
constexpr int kSlidingWindow = 2;

P3 mean_velocity(const SmplFrames& f, std::size_t i, int j) {
  P3 sum{0, 0, 0};
  int steps = 0;
  for (int k = -kSlidingWindow; k <= kSlidingWindow; ++k) {
    const long t = static_cast<long>(i) + k;
    if (t - 1 < 0 || t >= static_cast<long>(f.frames())) continue;
    const P3 d = sub(f.at(static_cast<std::size_t>(t), j), f.at(static_cast<std::size_t>(t - 1), j));
    for (int c = 0; c < 3; ++c) sum[c] += d[c];
    ++steps;
  }
  for (double& s : sum) s *= f.fps() / steps;
  return sum;
}

// The mean second difference centred on frames i-2 .. i+2 (those with both neighbours inside).
P3 mean_acceleration(const SmplFrames& f, std::size_t i, int j) {
  P3 sum{0, 0, 0};
  int steps = 0;
  for (int k = -kSlidingWindow; k <= kSlidingWindow; ++k) {
    const long t = static_cast<long>(i) + k;
    if (t - 1 < 0 || t + 1 >= static_cast<long>(f.frames())) continue;
    const auto u = static_cast<std::size_t>(t);
    const P3 next = f.at(u + 1, j), now = f.at(u, j), before = f.at(u - 1, j);
    for (int c = 0; c < 3; ++c) sum[c] += next[c] - 2 * now[c] + before[c];
    ++steps;
  }
  for (double& s : sum) s *= f.fps() * f.fps() / steps;
  return sum;
}

}  // namespace

std::vector<double> kinetic_features(const std::vector<double>& smpl, double fps) {
  const SmplFrames f(smpl, fps);
  std::vector<double> out(kKineticFeatures, 0);
  const double steps = static_cast<double>(f.frames() - 1);
  for (int j = 0; j < static_cast<int>(kSmplJoints); ++j) {
    double horizontal = 0, vertical = 0, acceleration = 0;
    for (std::size_t i = 1; i < f.frames(); ++i) {  // fairmotion's frames 1 .. T-1
      const P3 v = mean_velocity(f, i, j);
      horizontal += v[0] * v[0] + v[2] * v[2];
      vertical += v[1] * v[1];
      acceleration += norm(mean_acceleration(f, i, j));
    }
    out[3 * j] = horizontal / steps;
    out[3 * j + 1] = vertical / steps;
    out[3 * j + 2] = acceleration / steps;
  }
  return out;
}

// ---------------------------------------------------------------- geometric features

namespace {

// Points a relation may name besides joints.
constexpr int kOrigin = -1, kUp = -2, kDown = -3, kLowest = -4;  // kLowest: (0, lowest joint's y, 0)

enum class Relation {
  Move,    // the velocity of c relative to a, along a -> b, above threshold
  NMove,   // the velocity of d relative to a, along the normal (c - a) x (b - a), above threshold
  Plane,   // d's signed distance from the plane through a, b, c (normal (c - a) x (b - a)) above threshold
  NPlane,  // d's signed distance from the plane through c with normal b - a, above threshold
  Angle,   // the angle between b - a and d - c in (low, high) degrees
  Fast,    // a's speed above threshold
};
// Lengths the thresholds are in: AIST++'s SMPL rest-pose humerus, shoulder and hip widths.
enum class Unit { Humerus, Shoulders, Hips, Degrees };

struct Feature {
  Relation relation;
  int a, b, c, d;
  double low, high;  // a threshold is low (in unit); Angle: the open range (low, high)
  Unit unit;
};

// AIST++'s list (extract_manual_features), in its order. Its f_move takes the
// third joint as the moving one (the fourth is unused): kept, so that FID_g
// means what theirs does.
constexpr std::array<Feature, kGeometricFeatures> kFeatures = {{
    {Relation::NMove, kNeck, kRHip, kLHip, kRWrist, 1.8, 0, Unit::Humerus},
    {Relation::NMove, kNeck, kLHip, kRHip, kLWrist, 1.8, 0, Unit::Humerus},
    {Relation::NPlane, kChest, kNeck, kNeck, kRWrist, 0.2, 0, Unit::Humerus},
    {Relation::NPlane, kChest, kNeck, kNeck, kLWrist, 0.2, 0, Unit::Humerus},
    {Relation::Move, kBelly, kChest, kChest, kRWrist, 1.8, 0, Unit::Humerus},
    {Relation::Move, kBelly, kChest, kChest, kLWrist, 1.8, 0, Unit::Humerus},
    {Relation::Angle, kRElbow, kRShoulder, kRElbow, kRWrist, 0, 110, Unit::Degrees},
    {Relation::Angle, kLElbow, kLShoulder, kLElbow, kLWrist, 0, 110, Unit::Degrees},
    {Relation::NPlane, kLShoulder, kRShoulder, kLWrist, kRWrist, 2.5, 0, Unit::Shoulders},
    {Relation::Move, kLWrist, kRWrist, kRWrist, kLWrist, 1.4, 0, Unit::Humerus},
    {Relation::Move, kRWrist, kRoot, kLWrist, kRoot, 1.4, 0, Unit::Humerus},
    {Relation::Move, kLWrist, kRoot, kRWrist, kRoot, 1.4, 0, Unit::Humerus},
    {Relation::Fast, kRWrist, 0, 0, 0, 2.5, 0, Unit::Humerus},
    {Relation::Fast, kLWrist, 0, 0, 0, 2.5, 0, Unit::Humerus},
    {Relation::Plane, kRoot, kLHip, kLToes, kRAnkle, 0.38, 0, Unit::Humerus},
    {Relation::Plane, kRoot, kRHip, kRToes, kLAnkle, 0.38, 0, Unit::Humerus},
    {Relation::NPlane, kOrigin, kUp, kLowest, kRAnkle, 1.2, 0, Unit::Humerus},
    {Relation::NPlane, kOrigin, kUp, kLowest, kLAnkle, 1.2, 0, Unit::Humerus},
    {Relation::NPlane, kLHip, kRHip, kLAnkle, kRAnkle, 2.1, 0, Unit::Hips},
    {Relation::Angle, kRKnee, kRHip, kRKnee, kRAnkle, 0, 110, Unit::Degrees},
    {Relation::Angle, kLKnee, kLHip, kLKnee, kLAnkle, 0, 110, Unit::Degrees},
    {Relation::Fast, kRAnkle, 0, 0, 0, 2.5, 0, Unit::Humerus},
    {Relation::Fast, kLAnkle, 0, 0, 0, 2.5, 0, Unit::Humerus},
    {Relation::Angle, kNeck, kRoot, kRShoulder, kRElbow, 25, 180, Unit::Degrees},
    {Relation::Angle, kNeck, kRoot, kLShoulder, kLElbow, 25, 180, Unit::Degrees},
    {Relation::Angle, kNeck, kRoot, kRHip, kRKnee, 50, 180, Unit::Degrees},
    {Relation::Angle, kNeck, kRoot, kLHip, kLKnee, 50, 180, Unit::Degrees},
    {Relation::Plane, kRAnkle, kNeck, kLAnkle, kRoot, 0.5, 0, Unit::Humerus},
    {Relation::Angle, kNeck, kRoot, kOrigin, kUp, 70, 110, Unit::Degrees},
    {Relation::NPlane, kOrigin, kDown, kLowest, kRWrist, -1.2, 0, Unit::Humerus},
    {Relation::NPlane, kOrigin, kDown, kLowest, kLWrist, -1.2, 0, Unit::Humerus},
    {Relation::Fast, kRoot, 0, 0, 0, 2.3, 0, Unit::Humerus},
}};

// AIST++'s lengths, from the SMPL rest-pose joints it lists (m).
double unit_length(Unit u) {
  switch (u) {
    case Unit::Humerus:
      return norm(sub({0.199113488, 0.236807942, -0.0180702247}, {0.454445392, 0.221158922, -0.0410167128}));
    case Unit::Shoulders:
      return norm(sub({0.199113488, 0.236807942, -0.0180702247}, {-0.191692337, 0.236928746, -0.0123055102}));
    case Unit::Hips:
      return norm(sub({0.0564076714, -0.323069185, 0.0109197125}, {-0.0624834076, -0.331302464, 0.0150412619}));
    case Unit::Degrees:
      return 1;
  }
  return 1;
}

// AIST++'s code divides a frame's displacement by 1/120 s on its 60-fps
// motion: its speeds are twice the true ones, so its speed thresholds hold at
// half their stated value. True speeds times 2 keep where they fire.
constexpr double kAistSpeedScale = 2;

P3 point(const SmplFrames& f, std::size_t t, int j) {
  switch (j) {
    case kOrigin:
      return {0, 0, 0};
    case kUp:
      return {0, 1, 0};
    case kDown:
      return {0, -1, 0};
    case kLowest: {
      double low = std::numeric_limits<double>::infinity();
      for (int k = 0; k < static_cast<int>(kSmplJoints); ++k) low = std::min(low, f.at(t, k)[1]);
      return {0, low, 0};
    }
    default:
      return f.at(t, j);
  }
}

// The velocity of p relative to a between frames t-1 and t, along direction (m/s, AIST++'s scale).
double relative_speed_along(const SmplFrames& f, std::size_t t, int a, int p, const P3& direction) {
  const P3 now = sub(point(f, t, p), point(f, t, a)), before = sub(point(f, t - 1, p), point(f, t - 1, a));
  const double length = norm(direction);
  if (!(length > 0)) return 0;
  return dot(sub(now, before), direction) / length * f.fps() * kAistSpeedScale;
}

// Does the feature hold at frame t (t >= 1)? A degenerate direction (two joints at one place) holds nothing.
bool holds(const Feature& x, const SmplFrames& f, std::size_t t) {
  const double threshold = x.low * unit_length(x.unit);
  const P3 a = point(f, t, x.a), b = point(f, t, x.b), c = point(f, t, x.c), d = point(f, t, x.d);
  switch (x.relation) {
    case Relation::Move:
      return relative_speed_along(f, t, x.a, x.c, sub(b, a)) > threshold;
    case Relation::NMove:
      return relative_speed_along(f, t, x.a, x.d, cross(sub(c, a), sub(b, a))) > threshold;
    case Relation::Plane: {
      const P3 n = cross(sub(c, a), sub(b, a));
      return norm(n) > 0 && dot(n, sub(d, a)) / norm(n) > threshold;
    }
    case Relation::NPlane: {
      const P3 n = sub(b, a);
      return norm(n) > 0 && dot(n, sub(d, c)) / norm(n) > threshold;
    }
    case Relation::Angle: {
      const P3 u = sub(b, a), v = sub(d, c);
      if (!(norm(u) > 0 && norm(v) > 0)) return false;
      const double degrees = std::acos(std::clamp(dot(u, v) / (norm(u) * norm(v)), -1.0, 1.0)) * 180 / M_PI;
      return degrees > x.low && degrees < x.high;
    }
    case Relation::Fast:
      return norm(sub(point(f, t, x.a), point(f, t - 1, x.a))) * f.fps() * kAistSpeedScale > threshold;
  }
  return false;
}

}  // namespace

std::vector<double> geometric_features(const std::vector<double>& smpl, double fps) {
  const SmplFrames f(smpl, fps);
  std::vector<double> out(kGeometricFeatures, 0);
  for (std::size_t t = 1; t < f.frames(); ++t)  // AIST++'s frames 1 .. T-1: the speeds need the frame before
    for (std::size_t k = 0; k < kGeometricFeatures; ++k) out[k] += holds(kFeatures[k], f, t);
  for (double& v : out) v /= static_cast<double>(f.frames() - 1);
  return out;
}

// ---------------------------------------------------------------- EDGE's foot contact

namespace {

// Float positions near 1 m hold ~1e-7 m; their second difference at 30 fps is
// ~1e-4 m/s^2 of pure rounding, which EDGE's division by the window's largest
// acceleration would blow up to a full score. Below this a root is still.
constexpr double kMinRootAcceleration = 0.01;  // m/s^2

}  // namespace

double foot_contact_score(const std::vector<double>& smpl, double fps) {
  const SmplFrames f(smpl, fps);
  const std::size_t n = f.frames() - 2;  // the accelerations: frames (t, t+1, t+2)
  std::vector<double> root(n);
  for (std::size_t t = 0; t < n; ++t) {
    P3 a = sub(sub(f.at(t + 2, kRoot), f.at(t + 1, kRoot)), sub(f.at(t + 1, kRoot), f.at(t, kRoot)));
    for (double& v : a) v *= fps * fps;
    a[1] = std::max(0.0, a[1]);  // EDGE clamps the up-direction: falling needs no foot on the floor
    root[t] = norm(a);
  }
  const double top = *std::max_element(root.begin(), root.end());
  if (!(top > kMinRootAcceleration)) return 0;  // nothing to support (EDGE would divide by 0, or by rounding)
  // EDGE's foot speed is a 30-fps frame's displacement: metres per 1/30 s.
  auto horizontal = [&](std::size_t t, int j) {
    const P3 d = sub(f.at(t + 2, j), f.at(t + 1, j));
    return std::hypot(d[0], d[2]) * fps / 30;
  };
  double sum = 0;
  for (std::size_t t = 0; t < n; ++t) {
    const double left = std::min(horizontal(t, kLAnkle), horizontal(t, kLToes));
    const double right = std::min(horizontal(t, kRAnkle), horizontal(t, kRToes));
    sum += left * right * root[t] / top;
  }
  return sum / static_cast<double>(n);
}

// ---------------------------------------------------------------- windows and scores

WindowFeatures window_features(const ClipSet& clips, const SmplMap& map, const WindowOptions& o) {
  WindowFeatures w;
  for (const Clip* c : clips.clips) {
    const std::size_t frames = window_frames(c->fps, o.window_s), hop = window_frames(c->fps, o.hop_s);
    if (frames < 3) throw std::invalid_argument("window_features: a window needs 3 frames or more");
    for (std::size_t start = 0; start + frames <= c->frames(); start += hop) {
      const std::vector<double> smpl = to_smpl(*c, map, start, start + frames);
      w.kinetic.add(kinetic_features(smpl, c->fps));
      w.geometric.add(geometric_features(smpl, c->fps));
      w.pfc.push_back(foot_contact_score(smpl, c->fps));
    }
  }
  return w;
}

FeatureScale feature_scale(const Samples& reference) {
  const std::size_t n = reference.count(), d = reference.dims;
  if (n == 0) throw std::invalid_argument("feature_scale: no reference samples");
  FeatureScale s{std::vector<double>(d, 0), std::vector<double>(d, 0)};
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t k = 0; k < d; ++k) s.mean[k] += reference.row(i)[k] / static_cast<double>(n);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t k = 0; k < d; ++k) {
      const double c = reference.row(i)[k] - s.mean[k];
      s.std[k] += c * c / static_cast<double>(n);
    }
  for (double& v : s.std) v = std::max(kMinFeatureStd, std::sqrt(v));
  return s;
}

Samples normalized(const Samples& samples, const FeatureScale& scale) {
  if (scale.mean.size() != samples.dims) throw std::invalid_argument("normalized: a scale of another length");
  Samples out(samples.dims);
  out.values = samples.values;
  for (std::size_t i = 0; i < out.values.size(); ++i) {
    const std::size_t k = i % samples.dims;
    out.values[i] = (out.values[i] - scale.mean[k]) / scale.std[k];
  }
  return out;
}

double mean_pairwise_distance(const Samples& s) {
  const std::size_t n = s.count();
  if (n < 2) return kNaN;
  double sum = 0;
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j) {
      double sq = 0;
      for (std::size_t k = 0; k < s.dims; ++k) sq += (s.row(i)[k] - s.row(j)[k]) * (s.row(i)[k] - s.row(j)[k]);
      sum += std::sqrt(sq);
    }
  return sum / (static_cast<double>(n) * static_cast<double>(n - 1) / 2);
}

namespace {

// FID of already-normalized samples against a fitted reference; NaN under two samples.
double fid(const Samples& normalized_samples, const Gaussian& reference) {
  return normalized_samples.count() < 2 ? kNaN : frechet_distance(fit_gaussian(normalized_samples), reference);
}

// FID between the windows of the even-numbered and the odd-numbered clips.
void halves_floor(const ClipSet& training, DistributionReference& r) {
  ClipSet half[2];
  for (std::size_t i = 0; i < training.clips.size(); ++i) half[i % 2].clips.push_back(training.clips[i]);
  WindowFeatures w[2] = {window_features(half[0], r.map, r.options), window_features(half[1], r.map, r.options)};
  r.halves_windows[0] = w[0].count();
  r.halves_windows[1] = w[1].count();
  r.halves_fid_k = r.halves_fid_g = kNaN;
  if (w[0].count() < 2 || w[1].count() < 2) return;
  r.halves_fid_k = frechet_distance(fit_gaussian(normalized(w[0].kinetic, r.kinetic_scale)),
                                    fit_gaussian(normalized(w[1].kinetic, r.kinetic_scale)));
  r.halves_fid_g = frechet_distance(fit_gaussian(normalized(w[0].geometric, r.geometric_scale)),
                                    fit_gaussian(normalized(w[1].geometric, r.geometric_scale)));
}

}  // namespace

DistributionReference distribution_reference(const ClipSet& training, const SmplMap& map, const std::string& file,
                                             const WindowOptions& options) {
  DistributionReference r;
  r.map = map;
  r.options = options;
  const WindowFeatures w = window_features(training, map, options);
  r.windows = w.count();
  if (r.windows < 2)
    throw InputError(file, 0, "clips",
                     fmt::format("the training clips hold {} window(s) of {:g} s: FID needs two or more", r.windows,
                                 options.window_s));
  r.kinetic_scale = feature_scale(w.kinetic);
  r.geometric_scale = feature_scale(w.geometric);
  const Samples k = normalized(w.kinetic, r.kinetic_scale), g = normalized(w.geometric, r.geometric_scale);
  r.kinetic = fit_gaussian(k);
  r.geometric = fit_gaussian(g);
  r.div_k = mean_pairwise_distance(k);
  r.div_g = mean_pairwise_distance(g);
  r.pfc = mean_value(w.pfc) * 1e4;
  halves_floor(training, r);
  return r;
}

std::optional<Distribution> distribution(const WindowFeatures& w, const DistributionReference& r) {
  if (w.count() == 0) return std::nullopt;
  const Samples k = normalized(w.kinetic, r.kinetic_scale), g = normalized(w.geometric, r.geometric_scale);
  Distribution d;
  d.windows = w.count();
  d.fid_k = fid(k, r.kinetic);
  d.fid_g = fid(g, r.geometric);
  d.div_k = mean_pairwise_distance(k);
  d.div_g = mean_pairwise_distance(g);
  d.pfc = mean_value(w.pfc) * 1e4;
  return d;
}

std::optional<Distribution> distribution(const ClipSet& clips, const DistributionReference& r) {
  return distribution(window_features(clips, r.map, r.options), r);
}

}  // namespace chor::eval
