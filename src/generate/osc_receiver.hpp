// Frames in chor's OSC format (generate/osc_sender.hpp: one bundle a frame,
// /chor/vK/frame ifi then /chor/vK/joint/NAME fff per joint) received over
// UDP, for chor live. What a real network does to them is counted, never
// thrown: a datagram that is not OSC, a frame with a joint missing, unknown,
// not finite or over 1 km out is malformed; a frame not newer than the last one taken
// (late, duplicated, out of order) is dropped; datagrams from a second
// sender are ignored while the sender whose frames are taken keeps sending
// (a sender holds the stream from its first whole frame until it has been
// quiet for 2 s: then another, a tracker started again, is heard).
//
// The same parser reads KinectV2-OSC (github.com/microcosm/KinectV2-OSC,
// the bridge that broadcasts a Kinect v2's bodies from Windows): a message a
// joint, /bodies/{trackingId}/joints/{JointType} fff[s] (metres, the
// sensor's camera space, the trackingState string passed by), one datagram
// each, and /bodies/{id}/hands/... (passed by). A frame is a body's joints
// from the first to the last of the skeleton's; a joint seen twice before
// that closes the frame cut short (malformed). Frames have no index or time
// of their own: they are numbered as they come and timed by their arrival.
// One body holds the stream as a sender does; another body's joints are
// foreign until it has been quiet for 2 s.
#pragma once
#include <chrono>
#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "motion/skeleton.hpp"

namespace chor::generate {

using Clock = std::chrono::steady_clock;

// What the datagrams look like: chor's own frames, or a Kinect bridge's joints.
enum class OscLayout { chor, kinect_v2_osc };

// "chor" or "kinectv2-osc"; ParameterError naming `option` otherwise.
OscLayout osc_layout_from_name(const std::string& name, const std::string& option = "--input");

struct ReceivedFrame {
  long index = 0;
  double seconds = 0;          // the sender's time of the frame
  std::vector<float> positions;  // [joints * 3], the skeleton's order
  Clock::time_point arrived;
};

struct OscInputCounts {
  long frames = 0;     // complete frames taken
  long malformed = 0;  // datagrams that are not OSC, and frames that are not whole or not finite
  long dropped = 0;    // frames not newer than the last taken
  long foreign = 0;    // datagrams from another sender (or body) while one holds the stream
};

// Parses datagrams, no sockets (the fuzz target feeds it bytes).
class OscFrameParser {
 public:
  // Frames of `skeleton`'s joints (by name) sent as variation `variation`; other variations are passed by.
  explicit OscFrameParser(const Skeleton& skeleton, int variation = 1, OscLayout layout = OscLayout::chor);
  ~OscFrameParser();
  OscFrameParser(const OscFrameParser&) = delete;
  OscFrameParser& operator=(const OscFrameParser&) = delete;

  // One datagram from `sender` (any text naming it), arrived at `when`:
  // the frames it completes are appended to `out`.
  void datagram(const void* data, std::size_t size, const std::string& sender, Clock::time_point when,
                std::vector<ReceivedFrame>& out);
  const OscInputCounts& counts() const { return counts_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  OscInputCounts counts_;
};

// A UDP socket on [HOST:]PORT (HOST: an address or name to bind, default all
// interfaces; PORT 1-65535, or 0 for a free one) feeding a parser.
// ParameterError naming `option` for a bad or taken address.
class OscListener {
 public:
  OscListener(const std::string& listen, const Skeleton& skeleton, std::string option = "--listen",
              OscLayout layout = OscLayout::chor);
  ~OscListener();
  OscListener(const OscListener&) = delete;
  OscListener& operator=(const OscListener&) = delete;

  int port() const { return port_; }
  // Waits at most `timeout_s` for a datagram, then takes every one waiting;
  // returns the frames they complete, in the order they came.
  std::vector<ReceivedFrame> receive(double timeout_s);
  const OscInputCounts& counts() const { return parser_.counts(); }

 private:
  int fd_ = -1, port_ = 0;
  OscFrameParser parser_;
  std::vector<unsigned char> buffer_;
};

}  // namespace chor::generate
