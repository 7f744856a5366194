// chor's OSC frames received (generate/osc_receiver.hpp): a whole frame is
// taken; what a real network does to a stream is counted, never thrown:
// late, duplicated and out-of-order frames dropped, cut or unreadable ones
// malformed, a second sender's ignored, another variation's passed by.
#include <cmath>
#include <cstdlib>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <lo/lo.h>

#include "common/errors.hpp"
#include "generate/osc_receiver.hpp"

namespace chor::generate {
namespace {

// A three-joint body is enough to parse.
Skeleton body() {
  Skeleton s;
  s.names = {"SpineBase", "Head", "HandLeft"};
  s.parents = {-1, 0, 0};
  return s;
}

struct Joint {
  std::string name;
  float x, y, z;
};

// One frame as chor's sender bundles it; `joints` as given (some may be left out or wrong).
std::vector<unsigned char> bundle(long index, float seconds, const std::vector<Joint>& joints, int variation = 1,
                                  const char* frame_types = "ifi") {
  lo_bundle b = lo_bundle_new(LO_TT_IMMEDIATE);
  const std::string prefix = "/chor/v" + std::to_string(variation);
  lo_message f = lo_message_new();
  if (std::string(frame_types) == "ifi") {
    lo_message_add_int32(f, static_cast<int>(index));
    lo_message_add_float(f, seconds);
    lo_message_add_int32(f, variation);
  } else {
    lo_message_add_string(f, "frame");
  }
  const std::string frame_path = prefix + "/frame";
  lo_bundle_add_message(b, frame_path.c_str(), f);
  std::vector<std::string> paths;
  for (const Joint& j : joints) paths.push_back(prefix + "/joint/" + j.name);
  for (std::size_t i = 0; i < joints.size(); ++i) {
    lo_message m = lo_message_new();
    lo_message_add_float(m, joints[i].x);
    lo_message_add_float(m, joints[i].y);
    lo_message_add_float(m, joints[i].z);
    lo_bundle_add_message(b, paths[i].c_str(), m);
  }
  std::vector<unsigned char> out(lo_bundle_length(b));
  std::size_t size = out.size();
  lo_bundle_serialise(b, out.data(), &size);  // into our buffer
  lo_bundle_free_recursive(b);
  return out;
}

std::vector<Joint> whole(float shift = 0) {
  return {{"SpineBase", shift, 1, 0}, {"Head", shift, 1.6f, 0}, {"HandLeft", shift + 0.3f, 1.3f, 0}};
}

struct Feed {
  OscFrameParser parser{body()};
  std::vector<ReceivedFrame> frames;
  void operator()(const std::vector<unsigned char>& d, const std::string& from = "127.0.0.1:5000") {
    parser.datagram(d.data(), d.size(), from, Clock::now(), frames);
  }
};

TEST(OscReceiver, AWholeFrameIsTakenInTheSkeletonsOrder) {
  Feed feed;
  std::vector<Joint> shuffled = whole(0.5f);
  std::swap(shuffled[0], shuffled[2]);
  feed(bundle(7, 0.25f, shuffled));
  ASSERT_EQ(feed.frames.size(), 1u);
  EXPECT_EQ(feed.frames[0].index, 7);
  EXPECT_FLOAT_EQ(static_cast<float>(feed.frames[0].seconds), 0.25f);
  EXPECT_EQ(feed.frames[0].positions, (std::vector<float>{0.5f, 1, 0, 0.5f, 1.6f, 0, 0.8f, 1.3f, 0}));
  EXPECT_EQ(feed.parser.counts().frames, 1);
  EXPECT_EQ(feed.parser.counts().malformed + feed.parser.counts().dropped + feed.parser.counts().foreign, 0);
}

TEST(OscReceiver, LateDuplicatedAndOutOfOrderFramesAreDropped) {
  Feed feed;
  feed(bundle(5, 0.1f, whole()));
  feed(bundle(5, 0.1f, whole()));  // duplicated
  feed(bundle(3, 0.05f, whole()));  // late
  feed(bundle(8, 0.2f, whole()));   // 6 and 7 lost: taken
  feed(bundle(6, 0.15f, whole()));  // out of order, after 8
  ASSERT_EQ(feed.frames.size(), 2u);
  EXPECT_EQ(feed.frames[1].index, 8);
  EXPECT_EQ(feed.parser.counts().dropped, 3);
  EXPECT_EQ(feed.parser.counts().frames, 2);
}

TEST(OscReceiver, CutUnknownOrNonFiniteFramesAndGarbageAreMalformed) {
  Feed feed;
  std::vector<Joint> cut = whole();
  cut.pop_back();
  feed(bundle(1, 0.f, cut));  // a joint missing
  std::vector<Joint> unknown = whole();
  unknown[1].name = "Tail";
  feed(bundle(2, 0.f, unknown));
  std::vector<Joint> nan = whole();
  nan[2].y = std::nanf("");
  feed(bundle(3, 0.f, nan));
  std::vector<Joint> twice = whole();
  twice.push_back(twice[0]);
  feed(bundle(4, 0.f, twice));  // a joint given twice: the frame is taken when whole, the repeat is a stray
  std::vector<Joint> far = whole();
  far[0].x = 3e30f;  // a corrupted float
  feed(bundle(5, 0.f, far));
  feed(bundle(5, std::nanf(""), whole()));  // no time
  feed(bundle(6, 0.f, whole(), 1, "s"));    // a frame message of the wrong types
  const std::vector<unsigned char> garbage = {'#', 'b', 'u', 'n', 0, 1, 2, 3, 0xff};
  feed(garbage);
  feed({});
  const std::vector<unsigned char> other = bundle(9, 0.f, whole());
  feed(std::vector<unsigned char>(other.begin(), other.begin() + static_cast<std::ptrdiff_t>(other.size() / 2)));  // truncated
  EXPECT_EQ(feed.frames.size(), 1u) << "only frame 4 was whole";
  EXPECT_EQ(feed.parser.counts().malformed, 10)
      << "1, 2, 3, 4's stray joint, the far 5, the timeless 5, 6, the garbage, the empty and the truncated";
  feed(bundle(10, 0.3f, whole()));
  EXPECT_EQ(feed.frames.size(), 2u) << "the stream goes on";
}

TEST(OscReceiver, ASecondSenderIsIgnoredWhileTheFirstSendsAndAnotherVariationPassedBy) {
  OscFrameParser parser(body());
  std::vector<ReceivedFrame> frames;
  const Clock::time_point t0 = Clock::now();
  const auto feed = [&](const std::vector<unsigned char>& d, const std::string& from, double at) {
    parser.datagram(d.data(), d.size(), from, t0 + std::chrono::milliseconds(static_cast<long>(at * 1000)), frames);
  };
  feed({1, 2, 3}, "127.0.0.1:4999", 0);
  feed(bundle(1, 0.f, whole()), "127.0.0.1:5000", 0.1);  // garbage held nothing: this sender takes the stream
  feed(bundle(2, 0.f, whole()), "127.0.0.1:5001", 0.2);  // another, while it sends: ignored
  feed(bundle(3, 0.f, whole(), 2), "127.0.0.1:5000", 0.3);  // another variation: passed by
  feed(bundle(4, 0.f, whole()), "127.0.0.1:5000", 0.4);
  feed(bundle(0, 0.f, whole()), "127.0.0.1:5002", 1.0);  // still held: 0.6 s since its last frame
  feed(bundle(0, 0.f, whole()), "127.0.0.1:5002", 2.5);  // quiet 2 s: a tracker started again, from its frame 0
  feed(bundle(1, 0.f, whole()), "127.0.0.1:5002", 2.6);
  ASSERT_EQ(frames.size(), 4u);
  EXPECT_EQ(frames[1].index, 4);
  EXPECT_EQ(frames[2].index, 0);
  EXPECT_EQ(parser.counts().foreign, 2);
  EXPECT_EQ(parser.counts().malformed, 1);
  EXPECT_EQ(parser.counts().dropped, 0);
}

// One KinectV2-OSC message: /bodies/{body}/joints/{name} fff, with the tracking state when `state` is given.
std::vector<unsigned char> kinect_joint(const std::string& body, const Joint& j, const char* state = "Tracked") {
  lo_message m = lo_message_new();
  lo_message_add_float(m, j.x);
  lo_message_add_float(m, j.y);
  lo_message_add_float(m, j.z);
  if (state) lo_message_add_string(m, state);
  const std::string path = "/bodies/" + body + "/joints/" + j.name;
  std::vector<unsigned char> out(lo_message_length(m, path.c_str()));
  std::size_t size = out.size();
  lo_message_serialise(m, path.c_str(), out.data(), &size);
  lo_message_free(m);
  return out;
}

TEST(OscReceiver, KinectV2OscJointsMakeFramesNumberedAsTheyComeOneBodyHeld) {
  OscFrameParser parser(body(), 1, OscLayout::kinect_v2_osc);
  std::vector<ReceivedFrame> frames;
  const Clock::time_point t0 = Clock::now();
  double at = 0;
  const auto feed = [&](const std::vector<unsigned char>& d, double step = 0.001) {
    at += step;
    parser.datagram(d.data(), d.size(), "10.0.0.5:12345", t0 + std::chrono::microseconds(static_cast<long>(at * 1e6)), frames);
  };
  const auto frame = [&](const std::string& id, float shift, double first_step = 0.001) {
    bool first = true;
    for (const Joint& j : whole(shift)) feed(kinect_joint(id, j, first ? "Tracked" : nullptr), first ? first_step : 0.001), first = false;
  };
  frame("72057594037930000", 0.f);
  frame("72057594037930000", 0.1f, 0.030);  // 33 ms on: the bridge's next frame
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[0].index, 0);
  EXPECT_EQ(frames[1].index, 1);
  EXPECT_NEAR(frames[1].seconds - frames[0].seconds, 0.032, 1e-6) << "timed by the arrival of their last joints";
  EXPECT_FLOAT_EQ(frames[1].positions[6], 0.4f) << "HandLeft's x, shifted";
  // The hands' state passes by; a joint again before the frame is whole cuts it short.
  lo_message hands = lo_message_new();
  lo_message_add_string(hands, "Open");
  lo_message_add_string(hands, "High");
  std::vector<unsigned char> h(lo_message_length(hands, "/bodies/72057594037930000/hands/Left"));
  std::size_t size = h.size();
  lo_message_serialise(hands, "/bodies/72057594037930000/hands/Left", h.data(), &size);
  lo_message_free(hands);
  feed(h);
  feed(kinect_joint("72057594037930000", whole()[0]));
  feed(kinect_joint("72057594037930000", whole()[0]));
  EXPECT_EQ(parser.counts().malformed, 1) << "the frame cut short";
  feed(kinect_joint("72057594037930000", whole()[1]));
  feed(kinect_joint("72057594037930000", whole()[2]));
  EXPECT_EQ(frames.size(), 3u) << "the frame begun again is whole";
  // Another body, while this one is seen: foreign; once it has been gone 2 s, the other is heard.
  feed(kinect_joint("5", whole()[0]));
  EXPECT_EQ(parser.counts().foreign, 1);
  feed(kinect_joint("5", whole()[0]), 2.5);
  feed(kinect_joint("5", whole()[1]));
  feed(kinect_joint("5", whole()[2]));
  EXPECT_EQ(frames.size(), 4u);
  // Not the bridge's: an unknown joint, the wrong types, another address.
  feed(kinect_joint("5", {"Tail", 0, 0, 0}));
  feed(bundle(9, 0.f, whole()));
  EXPECT_EQ(parser.counts().malformed, 1 + 1 + 4) << "the unknown joint, and the chor bundle's four messages";
  EXPECT_EQ(frames.size(), 4u);
}

TEST(OscReceiver, AListenerRefusesABadAddressNamingIt) {
  for (const std::string bad : {"70000", "x", "127.0.0.1:", "no-such-host.invalid:9000"}) {
    try {
      OscListener listener(bad, body());
      ADD_FAILURE() << bad << " is refused";
    } catch (const ParameterError& e) {
      EXPECT_NE(std::string(e.what()).find("--listen: '" + bad + "'"), std::string::npos) << e.what();
    }
  }
  OscListener any("127.0.0.1:0", body());
  EXPECT_GT(any.port(), 0);
  try {
    OscListener taken("127.0.0.1:" + std::to_string(any.port()), body());
    ADD_FAILURE() << "a port in use is refused";
  } catch (const ParameterError& e) {
    EXPECT_NE(std::string(e.what()).find("cannot be listened on"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace chor::generate
