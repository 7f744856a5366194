// chor replay: a recording played over OSC in real time, frame by frame as
// chor import puts it on Kinect25, at its own rate or --rate, looped; what
// liblo's oscdump receives is every frame and joint.
#include <chrono>

#include <gtest/gtest.h>

#include "motion/import.hpp"
#include "osc_dump.hpp"
#include "test_util.hpp"
#include "tiny_run.hpp"

namespace chor {
namespace {

using test::run_chor;

// salsa/02's first `frames` frames as chor import reads them at the file's rate (60 fps).
Clip take(std::size_t frames) {
  ImportOptions o = test::salsa_options();
  o.fps = 0;
  return slice_frames(import_clip(test::salsa("02.bvh"), o), 0, frames);
}

std::vector<test::SentFrame> frames_of(const Clip& clip, long count, double fps, int variation = 1) {
  std::vector<test::SentFrame> out;
  for (long i = 0; i < count; ++i) {
    const float* f = clip.frame(static_cast<std::size_t>(i) % clip.frames());
    out.push_back({i, i / fps, variation, std::vector<float>(f, f + 3 * clip.joints())});
  }
  return out;
}

TEST(Replay, SendsEveryFrameAndJointAtTheRecordingsOwnRate) {
  const Clip clip = take(30);
  ASSERT_DOUBLE_EQ(clip.fps, 60);
  test::OscDump dump;
  ASSERT_TRUE(dump.running());
  const auto began = std::chrono::steady_clock::now();
  const auto r = run_chor("replay " + test::salsa("02.bvh") + ":0-30 --fps-in 60 -q --osc " + dump.target());
  const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - began).count();
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_GE(took, 29 / 60.0) << "paced at 60 fps: frame 29 goes out 0.48 s after the first";
  test::expect_osc_frames(dump.stop(), frames_of(clip, 30, 60), clip.skeleton.names, 2e-6);
}

TEST(Replay, LoopsWithTheIndexRunningOnAndStopsAfterSeconds) {
  const Clip clip = take(10);
  test::OscDump dump;
  const auto r = run_chor("replay " + test::salsa("02.bvh") + ":0-10 --fps-in 60 --loop --rate 100 --seconds 0.25 "
                          "--variation 3 -q --osc " + dump.target());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  test::expect_osc_frames(dump.stop(), frames_of(clip, 25, 100, 3), clip.skeleton.names, 2e-6);
}

TEST(Replay, BadParametersAreRefusedNamingThem) {
  const std::string file = test::salsa("02.bvh");
  struct Case {
    std::string args, message;
  };
  const std::vector<Case> cases = {
      {file + " --osc 127.0.0.1:0", "--osc: '127.0.0.1:0' has port '0'"},
      {file + " --osc 127.0.0.1:9000 --rate -1", "--rate: -1 is not between 0"},
      {file + " --osc 127.0.0.1:9000 --rate 5000", "--rate: 5000 is not between 0"},
      {file + " --osc 127.0.0.1:9000 --seconds 0", "--seconds: 0 is not above 0"},
      {file + " --osc 127.0.0.1:9000 --variation 0", "--variation: 0 is not from 1 to 999"},
      {file + " --osc 127.0.0.1:9000 --faults 1.5", "--faults: 1.5 is not a share from 0 to 1"},
      {file + ":50-20 --osc 127.0.0.1:9000", "the range START-END needs START < END"},
      {file + ":0-999999 --osc 127.0.0.1:9000", "are not within the file's"},
  };
  for (const Case& c : cases) {
    const auto r = run_chor("replay " + c.args);
    EXPECT_EQ(r.exit_code, 2) << c.args << "\n" << r.output;
    EXPECT_NE(r.output.find(c.message), std::string::npos) << c.args << "\n" << r.output;
  }
  const auto missing = run_chor("replay /no/such/take.bvh --osc 127.0.0.1:9000");
  EXPECT_EQ(missing.exit_code, 1) << missing.output;
  EXPECT_NE(missing.output.find("/no/such/take.bvh"), std::string::npos) << missing.output;
}

}  // namespace
}  // namespace chor
