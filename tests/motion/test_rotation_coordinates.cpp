// Rotation coordinates: the 6D form, frames on the skeleton by construction,
// and encode/decode round trips on clips that are on their skeleton.
#include <cmath>
#include <numbers>
#include <random>

#include <gtest/gtest.h>

#include "common/errors.hpp"
#include "motion/bones.hpp"
#include "motion/coordinates.hpp"
#include "motion/import.hpp"
#include "motion/pose.hpp"
#include "motion/skeleton.hpp"
#include "test_util.hpp"

namespace chor {
namespace {

constexpr double kPi = std::numbers::pi;

double determinant(const Mat3& m) {
  return m[0] * (m[4] * m[8] - m[5] * m[7]) - m[1] * (m[3] * m[8] - m[5] * m[6]) + m[2] * (m[3] * m[7] - m[4] * m[6]);
}

// The largest entry of m^T m - I.
double orthonormality_error(const Mat3& m) {
  const Mat3 p = multiply(transpose(m), m);
  double worst = 0;
  for (int i = 0; i < 9; ++i) worst = std::max(worst, std::abs(p[i] - kIdentity3[i]));
  return worst;
}

Mat3 random_rotation(std::mt19937_64& rng, double spread) {
  std::uniform_real_distribution<double> angle(-spread, spread);
  return multiply(axis_rotation(1, angle(rng)), multiply(axis_rotation(0, angle(rng)), axis_rotation(2, angle(rng))));
}

TEST(SixD, AnySixNumbersDecodeToARotation) {
  std::mt19937_64 rng(7);
  std::normal_distribution<float> value(0.f, 3.f);
  std::vector<std::array<float, 6>> cases = {
      {0, 0, 0, 0, 0, 0}, {1, 0, 0, 2, 0, 0}, {0, 0, 0, 0, 1, 0}, {1e-20f, 0, 0, 0, 1e-20f, 0}, {-5, 1, 2, 10, -2, -4}};
  for (int i = 0; i < 200; ++i) cases.push_back({value(rng), value(rng), value(rng), value(rng), value(rng), value(rng)});
  for (const auto& six : cases) {
    const Mat3 r = rotation_from_6d(six.data());
    EXPECT_LT(orthonormality_error(r), 1e-12);
    EXPECT_NEAR(determinant(r), 1, 1e-12);
  }
  // Gram-Schmidt keeps the first column's direction.
  const float six[6] = {0, 0, 2, 1, 1, 0};
  const Mat3 r = rotation_from_6d(six);
  EXPECT_NEAR(r[0], 0, 1e-12);
  EXPECT_NEAR(r[3], 0, 1e-12);
  EXPECT_NEAR(r[6], 1, 1e-12);
}

TEST(SixD, ARotationComesBackFromItsSixNumbers) {
  std::mt19937_64 rng(3);
  for (int i = 0; i < 100; ++i) {
    const Mat3 r = random_rotation(rng, kPi);
    float six[6];
    rotation_to_6d(r, six);
    const Mat3 back = rotation_from_6d(six);
    for (int k = 0; k < 9; ++k) ASSERT_NEAR(back[k], r[k], 1e-6) << "rotation " << i << " entry " << k;
  }
}

// Kinect25 with the rest offsets of the CMU skeleton's rest pose (standard.bvh).
const Skeleton& kinect_with_rest() {
  static const Skeleton s = [] {
    ImportOptions o;
    const Clip rest = import_clip(test::shared_data("cmu-dance/standard.bvh"), o);
    return rest.skeleton;
  }();
  return s;
}

int joint(const Skeleton& s, const char* name) { return static_cast<int>(*s.find(name)); }

// A clip on the skeleton by construction: forward kinematics of random joint
// rotations on the rest offsets, the root walking a curve and turning through
// more than a full turn, tilted about X (so its heading is exactly `yaw`).
Clip posed_clip(const Skeleton& s, std::size_t frames, std::vector<double>& yaw) {
  std::mt19937_64 rng(11);
  const std::vector<int> order = depth_first_order(s, children_of(s));
  Clip clip;
  clip.skeleton = s;
  clip.positions.resize(frames * s.size() * 3);
  std::vector<Mat3> local(s.size());
  yaw.resize(frames);
  for (std::size_t t = 0; t < frames; ++t) {
    for (std::size_t j = 0; j < s.size(); ++j) local[j] = random_rotation(rng, 0.8);
    yaw[t] = std::remainder(0.1 * t - 0.5, 2 * kPi);
    const int root = root_joint(s);
    local[root] = multiply(axis_rotation(1, yaw[t]), axis_rotation(0, 0.3 * std::sin(0.2 * t)));
    const Vec3 at = {0.05 * t + std::sin(0.3 * t), 0.9 + 0.05 * std::cos(0.5 * t), -0.03 * t};
    forward_kinematics(s, s.rest_offsets, order, local, at, clip.frame(t));
  }
  return clip;
}

// Decodes every frame after the first from the state at frame 0; the worst
// joint error against the clip (metres), and the headings met on the way.
double decode_error(const FrameCodec& codec, const Clip& clip, std::vector<double>* headings = nullptr) {
  const std::vector<Vec3> body = codec.body_of(clip, "clip");
  const std::vector<float> f = codec.encode_clip(clip);
  StreamState state = codec.last_state(slice_frames(clip, 0, 1), body);
  std::vector<float> out(clip.joints() * 3);
  double worst = 0;
  for (std::size_t t = 1; t < clip.frames(); ++t) {
    codec.decode(f.data() + t * codec.width(), body, state, out.data());
    for (std::size_t v = 0; v < out.size(); ++v) worst = std::max(worst, std::abs(double(out[v]) - clip.frame(t)[v]));
    if (headings) headings->push_back(state.heading);
  }
  return worst;
}

TEST(RotationCoordinates, Kinect25FramesHold112ValuesNotJointsTimesThree) {
  const FrameCodec codec(Coordinates::Rotations, kinect_with_rest());
  EXPECT_EQ(codec.width(), 4 + 6 * 18);
  EXPECT_EQ(FrameCodec(Coordinates::RootRelative, kinect_with_rest()).width(), 75);
}

TEST(RotationCoordinates, ARigidClipComesBackWithItsRootPathAndHeading) {
  const Skeleton& s = kinect_with_rest();
  std::vector<double> yaw;
  const Clip clip = posed_clip(s, 90, yaw);
  const FrameCodec codec(Coordinates::Rotations, s);
  const std::vector<float> f = codec.encode_clip(clip);
  ASSERT_EQ(f.size(), 90u * codec.width());
  // The root's slot: velocity in its heading frame, height, heading rate.
  for (std::size_t t = 1; t < 90; ++t) {
    const float* m = f.data() + t * codec.width();
    EXPECT_NEAR(m[1], clip.frame(t)[1], 1e-6) << "the root's height";
    EXPECT_NEAR(m[3], 0.1, 1e-5) << "frame " << t << ": the heading turns 0.1 rad a frame, across the wrap";
  }
  EXPECT_NEAR(f[3], f[codec.width() + 3], 1e-7) << "frame 0 turns as frame 1";
  std::vector<double> headings;
  EXPECT_LT(decode_error(codec, clip, &headings), 1e-4) << "0.1 mm";
  for (std::size_t t = 1; t < 90; ++t)
    EXPECT_NEAR(std::remainder(headings[t - 1] - yaw[t], 2 * kPi), 0, 1e-5) << "heading at frame " << t;
}

TEST(RotationCoordinates, ARealBvhClipOnItsNativeSkeletonComesBack) {
  ImportOptions o;
  o.skeleton = SkeletonMode::Native;
  o.fps = 0;  // at the file's rate: resampling would blend poses, and the clip would not be rigid
  const Clip whole = import_clip(test::shared_data("cmu-dance/salsa/01.bvh"), o);
  const Clip clip = slice_frames(whole, 0, std::min<std::size_t>(whole.frames(), 300));
  const FrameCodec codec(Coordinates::Rotations, clip.skeleton);
  EXPECT_LT(decode_error(codec, clip), 1e-4) << "0.1 mm on a rigid BVH skeleton of " << clip.joints() << " joints";
}

// Whatever the numbers (a network's sample), a decoded frame is on the body:
// every bone and the distances across the pelvis and shoulder girdle.
TEST(RotationCoordinates, RandomModelFramesDecodeOntoTheBody) {
  const Skeleton& s = kinect_with_rest();
  const FrameCodec codec(Coordinates::Rotations, s);
  std::vector<Vec3> body = s.rest_offsets;
  for (Vec3& o : body) o = {o[0] * 1.1, o[1] * 1.1, o[2] * 1.1};  // someone taller than the rest pose
  std::vector<double> lengths(s.size(), 0);
  for (std::size_t j = 0; j < s.size(); ++j) lengths[j] = std::hypot(body[j][0], body[j][1], body[j][2]);
  auto across = [&](const char* a, const char* b, const float* frame) {
    const int ja = joint(s, a), jb = joint(s, b);
    return point_distance(frame + 3 * ja, frame + 3 * jb);
  };
  const std::vector<int> order = depth_first_order(s, children_of(s));
  std::vector<float> rest_frame(s.size() * 3);
  forward_kinematics(s, body, order, std::vector<Mat3>(s.size(), kIdentity3), {0, 0, 0}, rest_frame.data());
  const std::pair<const char*, const char*> girdles[] = {{"HipLeft", "HipRight"},
                                                         {"ShoulderLeft", "ShoulderRight"},
                                                         {"Neck", "ShoulderLeft"},
                                                         {"Neck", "ShoulderRight"}};
  std::mt19937_64 rng(5);
  std::normal_distribution<float> noise(0.f, 2.f);
  std::vector<float> f(codec.width()), out(s.size() * 3);
  StreamState state{{3, 0, -2}, 1};
  for (int t = 0; t < 100; ++t) {
    for (float& v : f) v = noise(rng);
    codec.decode(f.data(), body, state, out.data());
    const std::vector<double> l = bone_lengths(s, out.data());
    for (std::size_t j = 0; j < s.size(); ++j) ASSERT_NEAR(l[j], lengths[j], 1e-5) << s.names[j] << " frame " << t;
    for (auto [a, b] : girdles)
      ASSERT_NEAR(across(a, b, out.data()), across(a, b, rest_frame.data()), 1e-5) << a << "-" << b << " frame " << t;
    EXPECT_GT(state.heading, -kPi);
    EXPECT_LE(state.heading, kPi);
  }
}

TEST(RotationCoordinates, RefusesASkeletonWithoutRestOffsetsOrNotATree) {
  try {
    FrameCodec(Coordinates::Rotations, kinect25_skeleton(), "corpus.json");
    FAIL() << "Kinect's skeleton has no rest offsets";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("corpus.json"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("skeleton.rest_offsets"), std::string::npos) << e.what();
  }
  Skeleton loop = kinect_with_rest();
  loop.parents[0] = 1;  // SpineBase under SpineMid, SpineMid under SpineBase: no root
  try {
    FrameCodec(Coordinates::Rotations, loop, "corpus.json");
    FAIL() << "a skeleton with a loop";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("skeleton.parents"), std::string::npos) << e.what();
  }
  EXPECT_EQ(FrameCodec(Coordinates::World, kinect25_skeleton()).width(), 75) << "positions need no rest offsets";
}

TEST(RotationCoordinates, RefusesABodyWithABoneOfNoLength) {
  const Skeleton& s = kinect_with_rest();
  std::vector<double> yaw;
  Clip clip = posed_clip(s, 5, yaw);
  const int hand = joint(s, "HandLeft"), wrist = joint(s, "WristLeft");
  for (std::size_t t = 0; t < clip.frames(); ++t)
    for (int a = 0; a < 3; ++a) clip.frame(t)[3 * hand + a] = clip.frame(t)[3 * wrist + a];
  try {
    FrameCodec(Coordinates::Rotations, s).body_of(clip, "prime.bvh");
    FAIL() << "a hand on its wrist";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("prime.bvh"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("WristLeft-HandLeft"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace chor
