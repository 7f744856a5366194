// The distribution measures (FID, diversity, foot contact) and rigid-body
// stretch, on synthetic Kinect25 dancers whose answers are known: a rest pose
// moved by forward kinematics (segments turned about their joints, so every
// rigid distance stays put).
#include <cmath>
#include <functional>
#include <random>

#include <gtest/gtest.h>

#include "common/errors.hpp"
#include "eval/distribution.hpp"
#include "eval/frechet.hpp"
#include "eval/metrics.hpp"
#include "synthetic_clip.hpp"
#include "test_util.hpp"

namespace chor::eval {
namespace {

constexpr double kFps = 30;

// Kinect25 standing, facing +Z, its left at +X (metres, SDK order).
const std::vector<Vec3> kRest = {
    {0, 1.00, 0},       {0, 1.25, 0},     {0, 1.55, 0},       {0, 1.70, 0},     {0.18, 1.48, 0},
    {0.18, 1.20, 0},    {0.18, 0.95, 0},  {0.18, 0.88, 0},    {-0.18, 1.48, 0}, {-0.18, 1.20, 0},
    {-0.18, 0.95, 0},   {-0.18, 0.88, 0}, {0.09, 0.95, 0},    {0.09, 0.52, 0},  {0.09, 0.10, 0},
    {0.09, 0.03, 0.12}, {-0.09, 0.95, 0}, {-0.09, 0.52, 0},   {-0.09, 0.10, 0}, {-0.09, 0.03, 0.12},
    {0, 1.48, 0},       {0.18, 0.80, 0},  {0.21, 0.88, 0.03}, {-0.18, 0.80, 0}, {-0.21, 0.88, 0.03}};

enum K : int {
  SpineBase = 0,
  ShoulderLeft = 4,
  ElbowLeft = 5,
  ShoulderRight = 8,
  ElbowRight = 9,
  HipLeft = 12,
  KneeLeft = 13,
  AnkleLeft = 14,
  FootLeft = 15,
  HipRight = 16,
  KneeRight = 17,
  AnkleRight = 18,
  FootRight = 19
};

using Pose = std::vector<Vec3>;

// The joints of `chain` turned by angle (radians) about the X axis through `pivot`.
void turn_x(Pose& p, int pivot, std::initializer_list<int> chain, double angle) {
  const Vec3 o = p[pivot];
  for (int j : chain) {
    const double y = p[j][1] - o[1], z = p[j][2] - o[2];
    p[j][1] = o[1] + std::cos(angle) * y - std::sin(angle) * z;
    p[j][2] = o[2] + std::sin(angle) * y + std::cos(angle) * z;
  }
}

// Every joint turned by yaw about the vertical through the root, then moved by offset.
void place(Pose& p, double yaw, const Vec3& offset) {
  const Vec3 root = p[SpineBase];
  for (Vec3& q : p) {
    const double x = q[0] - root[0], z = q[2] - root[2];
    q[0] = root[0] + std::cos(yaw) * x + std::sin(yaw) * z + offset[0];
    q[1] += offset[1];
    q[2] = root[2] - std::sin(yaw) * x + std::cos(yaw) * z + offset[2];
  }
}

// A dancer's moves: arms swinging about the shoulders, the left knee bending,
// turning and travelling. Rigid by construction.
struct Moves {
  double arm = 0.8, arm_hz = 0.7, knee = 0.0, knee_hz = 0.5, turn = 0.4, travel = 0.3, phase = 0;
};

Pose dancer_pose(const Moves& m, double s) {
  Pose p = kRest;
  const double w = 2 * M_PI;
  turn_x(p, KneeLeft, {AnkleLeft, FootLeft}, -m.knee * (0.5 - 0.5 * std::cos(w * m.knee_hz * s)));
  turn_x(p, ShoulderLeft, {ElbowLeft, 6, 7, 21, 22}, m.arm * std::sin(w * m.arm_hz * s + m.phase));
  turn_x(p, ShoulderRight, {ElbowRight, 10, 11, 23, 24}, -m.arm * std::sin(w * m.arm_hz * s + m.phase));
  place(p, m.turn * s, {m.travel * std::sin(0.5 * s + m.phase), 0, m.travel * std::cos(0.5 * s)});
  return p;
}

Clip clip_of(const std::function<Pose(double)>& pose, double seconds) {
  return test::sampled_clip("dancer", kinect25_skeleton(), kFps, seconds, pose);
}

// The rest pose travelling along X at 0.5 m/s.
Clip gliding(double seconds) {
  return clip_of(
      [](double s) {
        Pose p = kRest;
        place(p, 0, {0.5 * s, 0, 0});
        return p;
      },
      seconds);
}
Clip dancer(const Moves& m, double seconds) {
  return clip_of([=](double s) { return dancer_pose(m, s); }, seconds);
}

// Dancers whose moves differ (seeded), so the reference's features spread.
std::vector<Clip> troupe(int count, double seconds, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<Clip> clips;
  for (int i = 0; i < count; ++i)
    clips.push_back(dancer({.arm = 0.3 + 1.2 * u(rng),
                            .arm_hz = 0.3 + u(rng),
                            .knee = 1.5 * u(rng),
                            .knee_hz = 0.2 + 0.8 * u(rng),
                            .turn = u(rng),
                            .travel = 0.6 * u(rng),
                            .phase = 6 * u(rng)},
                           seconds));
  return clips;
}

std::vector<Clip> with_noise(std::vector<Clip> clips, double sigma_m, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0, sigma_m);
  for (Clip& c : clips)
    for (float& v : c.positions) v += static_cast<float>(n(rng));
  return clips;
}

const WindowOptions kShort{.window_s = 2, .hop_s = 1};

DistributionReference reference_of(const std::vector<Clip>& clips) {
  return distribution_reference(clips, smpl_map(kinect25_skeleton(), "test"), "test", kShort);
}

// ---------------------------------------------------------------- Fréchet distance

Gaussian gaussian(std::vector<double> mean, std::vector<double> cov) {
  const std::size_t n = mean.size();
  return {n, std::move(mean), std::move(cov)};
}

TEST(EvalDistribution, FrechetDistanceOfDiagonalGaussiansIsTheClosedForm) {
  // Diagonal: |m1 - m2|^2 + sum (sqrt(a_k) - sqrt(b_k))^2.
  const Gaussian a = gaussian({0, 1, 2}, {4, 0, 0, 0, 1, 0, 0, 0, 9});
  const Gaussian b = gaussian({1, 1, 0}, {1, 0, 0, 0, 1, 0, 0, 0, 16});
  EXPECT_NEAR(frechet_distance(a, b), (1 + 0 + 4) + (1 + 0 + 1), 1e-10);
  EXPECT_NEAR(frechet_distance(a, a), 0, 1e-10);
  // The same turned by 30 degrees in the first plane (commuting covariances): the same distance.
  const double c = std::cos(M_PI / 6), s = std::sin(M_PI / 6);
  auto turned = [&](double d0, double d1, double d2) {
    return std::vector<double>{
        c * c * d0 + s * s * d1, c * s * (d0 - d1), 0, c * s * (d0 - d1), s * s * d0 + c * c * d1, 0, 0, 0, d2};
  };
  EXPECT_NEAR(frechet_distance(gaussian({0, 1, 2}, turned(4, 1, 9)), gaussian({1, 1, 0}, turned(1, 1, 16))), 7, 1e-10);
}

TEST(EvalDistribution, TraceOfTheRootOfAProductOfNonCommutingCovariances) {
  // 2 x 2: the root's eigenvalues are sqrt(l1), sqrt(l2), so its trace is
  // sqrt(tr(C1 C2) + 2 sqrt(det C1 det C2)).
  const std::vector<double> c1 = {2, 1, 1, 3}, c2 = {1, -0.5, -0.5, 4};
  const double tr = 2 * 1 + 1 * -0.5 + 1 * -0.5 + 3 * 4, det = (6 - 1) * (4 - 0.25);
  EXPECT_NEAR(trace_sqrt_product(c1, c2, 2), std::sqrt(tr + 2 * std::sqrt(det)), 1e-12);
}

TEST(EvalDistribution, JacobiEigenDecompositionRebuildsTheMatrix) {
  const std::size_t n = 6;
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g(0, 1);
  std::vector<double> x(n * n), a(n * n, 0);
  for (double& v : x) v = g(rng);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < n; ++j)
      for (std::size_t k = 0; k < n; ++k) a[i * n + j] += x[i * n + k] * x[j * n + k];
  std::vector<double> v;
  const std::vector<double> l = symmetric_eigen(a, n, &v);
  for (std::size_t k = 1; k < n; ++k) EXPECT_LE(l[k - 1], l[k]) << "ascending";
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < n; ++j) {
      double r = 0;
      for (std::size_t k = 0; k < n; ++k) r += v[i * n + k] * l[k] * v[j * n + k];
      EXPECT_NEAR(r, a[i * n + j], 1e-10) << i << "," << j;
    }
}

// ---------------------------------------------------------------- FID and diversity

TEST(EvalDistribution, FidIsZeroForTheSameDanceAndGrowsWithNoise) {
  const std::vector<Clip> clips = troupe(8, 10, 1);
  const DistributionReference ref = reference_of(clips);
  EXPECT_EQ(ref.windows, 8u * 9) << "9 windows of 2 s every 1 s in 10 s";
  const auto same = distribution(clips, ref);
  ASSERT_TRUE(same);
  EXPECT_NEAR(same->fid_k, 0, 1e-6);
  EXPECT_NEAR(same->fid_g, 0, 1e-6);
  EXPECT_NEAR(same->div_k, ref.div_k, 1e-9);
  double last_k = same->fid_k, last_g = same->fid_g;
  for (double cm : {1.0, 3.0, 10.0}) {
    const auto noisy = distribution(with_noise(clips, cm / 100, 7), ref);
    ASSERT_TRUE(noisy);
    EXPECT_GT(noisy->fid_k, last_k) << cm << " cm of noise";
    EXPECT_GT(noisy->fid_g, last_g) << cm << " cm of noise";
    last_k = noisy->fid_k;
    last_g = noisy->fid_g;
  }
}

TEST(EvalDistribution, OtherDancersOfTheSameKindScoreAboveZeroAndBelowNoise) {
  const DistributionReference ref = reference_of(troupe(8, 10, 1));
  const auto others = distribution(troupe(8, 10, 2), ref);
  const auto noisy = distribution(with_noise(troupe(8, 10, 1), 0.10, 7), ref);
  ASSERT_TRUE(others && noisy);
  EXPECT_GT(others->fid_k, 0.1);
  EXPECT_LT(others->fid_k, noisy->fid_k);
  EXPECT_TRUE(std::isfinite(ref.halves_fid_k));
  EXPECT_GT(ref.halves_fid_k, 0) << "two halves of one troupe are different dancers";
}

TEST(EvalDistribution, DiversityIsZeroForIdenticalWindowsOnly) {
  Samples same(3), apart(3);
  for (int i = 0; i < 4; ++i) same.add({1, 2, 3});
  EXPECT_DOUBLE_EQ(mean_pairwise_distance(same), 0);
  apart.add({0, 0, 0});
  apart.add({3, 4, 0});
  apart.add({0, 0, 0});
  EXPECT_NEAR(mean_pairwise_distance(apart), (5 + 0 + 5) / 3.0, 1e-12);
  EXPECT_TRUE(std::isnan(mean_pairwise_distance(Samples(3)))) << "no pair";
  // A still pose repeated: every window alike.
  const DistributionReference ref = reference_of(troupe(4, 10, 1));
  const std::vector<Clip> still = {clip_of([](double) { return kRest; }, 10)};
  const auto d = distribution(still, ref);
  ASSERT_TRUE(d);
  EXPECT_EQ(d->windows, 9u);
  EXPECT_NEAR(d->div_k, 0, 1e-9);
  EXPECT_NEAR(d->div_g, 0, 1e-9);
  EXPECT_GT(distribution(troupe(4, 10, 2), ref)->div_k, 0.5);
}

// ---------------------------------------------------------------- features

std::vector<double> smpl_of(const Clip& c) { return to_smpl(c, smpl_map(c.skeleton, "test"), 0, c.frames()); }

TEST(EvalDistribution, AStillClipHasNoKineticFeatures) {
  const Clip still = clip_of([](double) { return kRest; }, 2);
  for (double v : kinetic_features(smpl_of(still), kFps)) EXPECT_EQ(v, 0);
  // Gliding at 0.5 m/s along X: each joint's horizontal energy 0.25, no vertical, no acceleration.
  const Clip glide = gliding(2);
  const std::vector<double> k = kinetic_features(smpl_of(glide), kFps);
  ASSERT_EQ(k.size(), kKineticFeatures);
  for (std::size_t j = 0; j < kSmplJoints; ++j) {
    EXPECT_NEAR(k[3 * j], 0.25, 1e-4) << kSmplJointNames[j];
    EXPECT_NEAR(k[3 * j + 1], 0, 1e-6);
    EXPECT_NEAR(k[3 * j + 2], 0, 0.05) << "float rounding x 900";
  }
}

TEST(EvalDistribution, GeometricFeaturesSeeALiftedAnkleAndABentKnee) {
  const std::vector<double> standing = geometric_features(smpl_of(clip_of([](double) { return kRest; }, 1)), kFps);
  ASSERT_EQ(standing.size(), kGeometricFeatures);
  EXPECT_EQ(standing[16], 0) << "right ankle not lifted";
  EXPECT_EQ(standing[19], 0) << "right knee straight (180 degrees)";
  EXPECT_EQ(standing[28], 0) << "upright: the spine is not horizontal";
  EXPECT_EQ(standing[12], 0) << "a still wrist is not fast";
  // The right leg raised forward 90 degrees at the hip with the knee bent 90 degrees.
  const std::vector<double> raised =
      geometric_features(smpl_of(clip_of(
                             [](double) {
                               Pose p = kRest;
                               turn_x(p, HipRight, {KneeRight, AnkleRight, FootRight}, -M_PI / 2);
                               turn_x(p, KneeRight, {AnkleRight, FootRight}, M_PI / 2);
                               return p;
                             },
                             1)),
                         kFps);
  EXPECT_EQ(raised[16], 1) << "right ankle over 1.2 humerus lengths above the lowest joint";
  EXPECT_EQ(raised[19], 1) << "right knee bent under 110 degrees";
  EXPECT_EQ(raised[17], 0) << "the left ankle stays down";
}

TEST(EvalDistribution, FootContactIsZeroForPlantedFeetAndGrowsWhenTheySkate) {
  // The body sways its root with an acceleration while both feet stay planted.
  auto swaying = [](bool feet_follow) {
    return clip_of(
        [=](double s) {
          Pose p = kRest;
          const Vec3 offset{0.2 * std::sin(3 * s), 0, 0};
          for (std::size_t j = 0; j < p.size(); ++j) {
            const bool foot = j == AnkleLeft || j == FootLeft || j == AnkleRight || j == FootRight;
            if (foot && !feet_follow) continue;
            p[j][0] += offset[0];
          }
          return p;
        },
        5);
  };
  EXPECT_EQ(foot_contact_score(smpl_of(swaying(false)), kFps), 0);
  const double skating = foot_contact_score(smpl_of(swaying(true)), kFps);
  EXPECT_GT(skating, 1e-5);
  // One foot planted is support enough (EDGE multiplies the two feet's speeds).
  Clip one = swaying(true);
  const Clip planted = swaying(false);
  for (std::size_t t = 0; t < one.frames(); ++t)
    for (int j : {AnkleLeft, FootLeft})
      for (int k = 0; k < 3; ++k) one.frame(t)[j * 3 + k] = planted.frame(t)[j * 3 + k];
  EXPECT_EQ(foot_contact_score(smpl_of(one), kFps), 0);
  // Gliding at constant velocity: no acceleration to support.
  const Clip glide = gliding(2);
  EXPECT_EQ(foot_contact_score(smpl_of(glide), kFps), 0) << "float rounding is not acceleration";
}

TEST(EvalDistribution, TheSmplMapNamesTheJointsASkeletonLacks) {
  const Skeleton leg{{"SpineBase", "HipLeft", "KneeLeft"}, {-1, 0, 1}, {}};
  const std::string what = test::expect_input_error([&] { smpl_map(leg, "corpus.json"); }, "corpus.json", "skeleton");
  EXPECT_NE(what.find("SpineMid"), std::string::npos) << what;
  EXPECT_NE(what.find("HandRight"), std::string::npos) << what;
  EXPECT_EQ(what.find("KneeLeft,"), std::string::npos) << "present joints are not named";
  // Collars are midpoints of two Kinect joints.
  const SmplMap m = smpl_map(kinect25_skeleton(), "test");
  EXPECT_EQ(m.sources[13][0], 20);  // SpineShoulder
  EXPECT_EQ(m.sources[13][1], 4);   // ShoulderLeft
  EXPECT_EQ(m.sources[0][0], m.sources[0][1]) << "pelvis is SpineBase alone";
}

TEST(EvalDistribution, TooFewTrainingWindowsIsAnInputError) {
  const std::vector<Clip> short_clips = {dancer({}, 1.5)};
  EXPECT_THROW(reference_of(short_clips), InputError);
}

// ---------------------------------------------------------------- rigid-body stretch

TEST(EvalDistribution, RigidPairsKeepThePelvisAndLeaveOutABendingLeg) {
  const std::vector<Clip> training = {dancer({.knee = 1.5}, 6)};
  const RigidPairs r = rigid_pairs(training);
  auto has = [&](int a, int b) {
    for (const JointPair& p : r.pairs)
      if ((p.first == a && p.second == b) || (p.first == b && p.second == a)) return true;
    return false;
  };
  EXPECT_TRUE(has(HipLeft, HipRight)) << "siblings across the pelvis";
  EXPECT_TRUE(has(ShoulderLeft, ShoulderRight)) << "siblings across the shoulder girdle";
  EXPECT_TRUE(has(2, ShoulderLeft)) << "Neck-ShoulderLeft";
  EXPECT_TRUE(has(KneeLeft, AnkleLeft)) << "a bone";
  EXPECT_FALSE(has(HipLeft, AnkleLeft)) << "across a bending knee";
  EXPECT_TRUE(has(HipRight, AnkleRight)) << "the right knee stays straight";
  EXPECT_EQ(r.pairs.size(), r.length_m.size());
  const auto candidates = rigid_candidates(kinect25_skeleton());
  EXPECT_EQ(candidates.front(), kinect25_skeleton().bones().front()) << "bones first";
}

TEST(EvalDistribution, RigidStretchIsZeroForARigidBodyAndGrowsWhenAHipMoves) {
  const std::vector<Clip> training = {dancer({.knee = 1.5}, 6)};
  const RigidPairs r = rigid_pairs(training);
  const std::vector<Clip> turning = {dancer({.arm = 1.2, .knee = 1.5, .turn = 2, .phase = 1}, 4)};
  const DistanceDeviation rigid = distance_deviation(turning, r.pairs, r.length_m);
  EXPECT_LT(rigid.mean_m, 1e-6);
  EXPECT_LT(rigid.p95_m, 1e-6);
  // HipLeft 3 cm out to the side: its bone to SpineBase and its pairs to HipRight and SpineMid stretch.
  Clip splayed = turning[0];
  for (std::size_t t = 0; t < splayed.frames(); ++t) splayed.frame(t)[HipLeft * 3] += 0.03f;
  const DistanceDeviation moved = distance_deviation(std::vector<Clip>{splayed}, r.pairs, r.length_m);
  EXPECT_GT(moved.mean_m, 5e-4) << "a few of the pairs, by up to 3 cm";
  EXPECT_GT(moved.mean_m, 1000 * rigid.mean_m);
  EXPECT_GT(moved.mean_percent, 0.1);
  // The pelvis pair alone: HipLeft-HipRight is 18 cm, and moved by up to 3 cm.
  const std::vector<JointPair> pelvis = {{HipLeft, HipRight}};
  const DistanceDeviation hips = distance_deviation(std::vector<Clip>{splayed}, pelvis, {0.18});
  EXPECT_GT(hips.mean_m, 0.01);
  EXPECT_LT(hips.mean_m, 0.03 + 1e-6);
}

}  // namespace
}  // namespace chor::eval
