// libFuzzer: chor live's OSC input (generate/osc_receiver.hpp) must count
// any datagram it cannot take, never crash or grow. An input is records of
// [sender: 1 byte][size: 2 bytes, little-endian][datagram], so that frames
// from two senders, late, cut and repeated, reach one parser in turn. The
// input's first byte picks the layout: chor's frames or KinectV2-OSC's joints.
#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include "generate/osc_receiver.hpp"
#include "motion/skeleton.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using chor::generate::OscLayout;
  if (size == 0) return 0;
  const OscLayout layout = data[0] % 2 ? OscLayout::kinect_v2_osc : OscLayout::chor;
  ++data, --size;
  chor::generate::OscFrameParser parser(chor::kinect25_skeleton(), 1, layout);
  std::vector<chor::generate::ReceivedFrame> frames;
  auto when = chor::generate::Clock::now();
  for (std::size_t at = 0; at + 3 <= size;) {
    const std::string sender = data[at] % 2 ? "127.0.0.1:5001" : "127.0.0.1:5000";
    const std::size_t length = data[at + 1] | static_cast<std::size_t>(data[at + 2]) << 8;
    at += 3;
    const std::size_t n = std::min(length, size - at);
    parser.datagram(data + at, n, sender, when, frames);
    when += std::chrono::milliseconds(data[at - 3] & 0x80 ? 3000 : 16);  // now and then a sender goes quiet
    at += n;
  }
  const auto& c = parser.counts();
  if (c.frames != static_cast<long>(frames.size()) || c.malformed < 0 || c.dropped < 0 || c.foreign < 0) __builtin_trap();
  return 0;
}
