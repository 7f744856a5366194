// Generated frames as OpenSound Control over UDP (liblo), for live patches in
// Max, Pure Data, TouchDesigner and the like. One OSC bundle (timetag
// immediate) per frame and variation K (from 1):
//   /chor/vK/frame       ifi   frame index, time in seconds (frame / model fps), K
//   /chor/vK/joint/NAME  fff   x y z in metres, Y up (the JSON stream's values)
// NAME is the model skeleton's joint name (Kinect25: SpineBase, HandLeft, ...).
// The variation is in the address so that a patch picks one with [route] or
// [OSC-route] on /chor/v1 alone, keeping no state from message to message.
#pragma once
#include <string>
#include <vector>

#include "generate/generate.hpp"
#include "motion/clip.hpp"
#include "motion/skeleton.hpp"

namespace chor::generate {

class OscSender {
 public:
  // `target` is HOST:PORT (a name or an IPv4/IPv6 address; IPv6 in brackets,
  // [::1]:9000). A malformed target, a port outside 1-65535 or a host that does
  // not resolve is a ParameterError naming `option` and the value.
  explicit OscSender(const std::string& target, std::string option = "--osc");
  ~OscSender();  // closes its sockets
  OscSender(const OscSender&) = delete;
  OscSender& operator=(const OscSender&) = delete;

  // One frame of variation `variation` (from 1): positions [joints * 3] in
  // metres, joints as in `skeleton`. A failed send (no route, a full buffer) is
  // reported once on stderr and otherwise ignored: UDP has no receiver to wait
  // for, and the dance goes on whether anyone listens.
  void send_frame(long index, double seconds, int variation, const Skeleton& skeleton, const float* positions);

  // Bytes as one datagram to the target (frame_datagram's, as they are or
  // touched); a failed send is warned about as send_frame's.
  void send_datagram(const std::vector<unsigned char>& bytes);

  const std::string& target() const { return target_; }

 private:
  const std::vector<std::string>& joint_paths(int variation, const Skeleton& skeleton);

  std::string target_, option_;
  void* address_ = nullptr;  // lo_address (lo.h stays out of this header)
  std::string host_, port_;
  int raw_ = -1;             // send_datagram's socket, connected to the target when first used
  std::vector<std::vector<std::string>> paths_;  // [variation - 1]: "/chor/vK/frame", then each joint's
  bool warned_ = false;
};

// One frame as the datagram send_frame sends (the OSC bundle's bytes), for
// a sender that must touch them (chor replay --faults corrupts some).
std::vector<unsigned char> frame_datagram(long index, double seconds, int variation, const Skeleton& skeleton,
                                          const float* positions);

// One frame as the KinectV2-OSC bridge sends a tracked body's joints (the
// layout chor live --input kinectv2-osc reads, osc_receiver.hpp): a
// datagram a joint, /bodies/{body}/joints/{name} with x y z and "Tracked".
std::vector<std::vector<unsigned char>> kinect_v2_osc_datagrams(const std::string& body, const Skeleton& skeleton,
                                                                const float* positions);

// Plays clips (variations 1..K) over OSC at `fps`, frame t of every clip due
// t / fps after the first; frames past a shorter clip's end are not sent.
// `progress` is told after every frame (frames sent, frames in all) and may
// throw to stop the playback (the studio's jobs are cancelled so).
void play_over_osc(OscSender& sender, const std::vector<Clip>& clips, double fps, const Progress& progress = {});

}  // namespace chor::generate
