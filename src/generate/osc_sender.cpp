// OSC over UDP with liblo: one bundle per frame and variation (osc_sender.hpp).
#include "generate/osc_sender.hpp"

#include <netdb.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <cstdint>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <thread>

#include <fmt/format.h>
#include <lo/lo.h>

#include "common/errors.hpp"

namespace chor::generate {

namespace {

struct HostPort {
  std::string host, port;
};

// "HOST:PORT" or "[IPV6]:PORT" -> its parts, the port checked to be 1-65535.
HostPort split_target(const std::string& target, const std::string& option) {
  const auto bad = [&](const std::string& why) {
    return ParameterError(fmt::format("{}: '{}' {}", option, target, why));
  };
  const std::size_t colon = target.rfind(':');
  if (colon == std::string::npos || colon == 0) throw bad("is not HOST:PORT (for example 127.0.0.1:9000)");
  std::string host = target.substr(0, colon);
  const std::string port = target.substr(colon + 1);
  if (host.front() == '[') {
    if (host.size() < 3 || host.back() != ']') throw bad("is not HOST:PORT (an IPv6 host goes in brackets: [::1]:9000)");
    host = host.substr(1, host.size() - 2);
  } else if (host.find(':') != std::string::npos) {
    throw bad("is not HOST:PORT (an IPv6 host goes in brackets: [::1]:9000)");
  }
  long number = 0;
  const char* end = port.data() + port.size();
  const auto [ptr, ec] = std::from_chars(port.data(), end, number);
  if (port.empty() || ec != std::errc() || ptr != end || number < 1 || number > 65535)
    throw bad(fmt::format("has port '{}': a UDP port is a number from 1 to 65535", port));
  return {host, port};
}

// Resolves now, so that a mistyped host is refused before any generation
// (liblo would resolve at the first send and fail every frame quietly).
void check_resolves(const HostPort& hp, const std::string& target, const std::string& option) {
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_DGRAM;
  hints.ai_flags = AI_NUMERICSERV;
  addrinfo* found = nullptr;
  if (const int rc = getaddrinfo(hp.host.c_str(), hp.port.c_str(), &hints, &found); rc != 0)
    throw ParameterError(fmt::format("{}: '{}': host '{}' does not resolve ({})", option, target, hp.host,
                                     gai_strerror(rc)));
  freeaddrinfo(found);
}

lo_address as_address(void* address) { return static_cast<lo_address>(address); }

}  // namespace

OscSender::OscSender(const std::string& target, std::string option) : target_(target), option_(std::move(option)) {
  const HostPort hp = split_target(target_, option_);
  check_resolves(hp, target_, option_);
  host_ = hp.host, port_ = hp.port;
  address_ = lo_address_new(hp.host.c_str(), hp.port.c_str());
  if (!address_) throw ParameterError(fmt::format("{}: '{}' is not an address liblo can send to", option_, target_));
}

OscSender::~OscSender() {
  lo_address_free(as_address(address_));
  if (raw_ >= 0) ::close(raw_);
}

void OscSender::send_datagram(const std::vector<unsigned char>& bytes) {
  if (raw_ < 0) {
    addrinfo hints{};
    hints.ai_family = AF_UNSPEC;
    hints.ai_socktype = SOCK_DGRAM;
    hints.ai_flags = AI_NUMERICSERV;
    addrinfo* found = nullptr;
    if (getaddrinfo(host_.c_str(), port_.c_str(), &hints, &found) == 0) {
      raw_ = socket(found->ai_family, SOCK_DGRAM | SOCK_CLOEXEC, 0);
      if (raw_ >= 0 && connect(raw_, found->ai_addr, found->ai_addrlen) != 0) ::close(raw_), raw_ = -1;
      freeaddrinfo(found);
    }
  }
  if ((raw_ < 0 || ::send(raw_, bytes.data(), bytes.size(), 0) < 0) && !warned_) {
    warned_ = true;
    fmt::print(stderr, "chor: warning: {} {}: sending OSC failed; going on, not saying so again\n", option_, target_);
  }
}

namespace {

// The bundle of one frame: /chor/vK/frame, then each joint's message (`paths`: those addresses).
lo_bundle frame_bundle(long index, double seconds, int variation, const std::vector<std::string>& paths,
                       std::size_t joints, const float* positions) {
  lo_bundle bundle = lo_bundle_new(LO_TT_IMMEDIATE);
  lo_message frame = lo_message_new();
  lo_message_add_int32(frame, static_cast<std::int32_t>(index));
  lo_message_add_float(frame, static_cast<float>(seconds));
  lo_message_add_int32(frame, variation);
  lo_bundle_add_message(bundle, paths[0].c_str(), frame);
  for (std::size_t j = 0; j < joints; ++j) {
    lo_message joint = lo_message_new();
    for (int axis = 0; axis < 3; ++axis) lo_message_add_float(joint, positions[j * 3 + axis]);
    lo_bundle_add_message(bundle, paths[j + 1].c_str(), joint);
  }
  return bundle;
}

std::vector<std::string> paths_of(int variation, const Skeleton& skeleton) {
  std::vector<std::string> paths = {fmt::format("/chor/v{}/frame", variation)};
  for (const std::string& name : skeleton.names) paths.push_back(fmt::format("/chor/v{}/joint/{}", variation, name));
  return paths;
}

}  // namespace

// The addresses of one variation, made once: "/chor/vK/frame", then "/chor/vK/joint/NAME" per joint.
const std::vector<std::string>& OscSender::joint_paths(int variation, const Skeleton& skeleton) {
  const std::size_t k = static_cast<std::size_t>(variation - 1);
  if (paths_.size() <= k) paths_.resize(k + 1);
  std::vector<std::string>& paths = paths_[k];
  if (paths.size() != skeleton.size() + 1) {
    paths = paths_of(variation, skeleton);
  }
  return paths;
}

std::vector<unsigned char> frame_datagram(long index, double seconds, int variation, const Skeleton& skeleton,
                                          const float* positions) {
  lo_bundle bundle = frame_bundle(index, seconds, variation, paths_of(variation, skeleton), skeleton.size(), positions);
  std::size_t size = 0;
  void* bytes = lo_bundle_serialise(bundle, nullptr, &size);
  std::vector<unsigned char> out(static_cast<unsigned char*>(bytes), static_cast<unsigned char*>(bytes) + size);
  std::free(bytes);
  lo_bundle_free_recursive(bundle);
  return out;
}

std::vector<std::vector<unsigned char>> kinect_v2_osc_datagrams(const std::string& body, const Skeleton& skeleton,
                                                                const float* positions) {
  std::vector<std::vector<unsigned char>> out;
  out.reserve(skeleton.size());
  for (std::size_t j = 0; j < skeleton.size(); ++j) {
    lo_message m = lo_message_new();
    lo_message_add_float(m, positions[3 * j]);
    lo_message_add_float(m, positions[3 * j + 1]);
    lo_message_add_float(m, positions[3 * j + 2]);
    lo_message_add_string(m, "Tracked");
    const std::string path = fmt::format("/bodies/{}/joints/{}", body, skeleton.names[j]);
    std::size_t size = 0;
    void* bytes = lo_message_serialise(m, path.c_str(), nullptr, &size);
    out.emplace_back(static_cast<unsigned char*>(bytes), static_cast<unsigned char*>(bytes) + size);
    std::free(bytes);
    lo_message_free(m);
  }
  return out;
}

void OscSender::send_frame(long index, double seconds, int variation, const Skeleton& skeleton,
                           const float* positions) {
  lo_bundle bundle = frame_bundle(index, seconds, variation, joint_paths(variation, skeleton), skeleton.size(), positions);
  const int sent = lo_send_bundle(as_address(address_), bundle);
  lo_bundle_free_recursive(bundle);
  if (sent < 0 && !warned_) {
    warned_ = true;
    fmt::print(stderr, "chor: warning: {} {}: sending OSC failed ({}); going on, not saying so again\n", option_,
               target_, lo_address_errstr(as_address(address_)));
  }
}

void play_over_osc(OscSender& sender, const std::vector<Clip>& clips, double fps, const Progress& progress) {
  std::size_t frames = 0;
  for (const Clip& c : clips) frames = std::max(frames, c.frames());
  const auto start = std::chrono::steady_clock::now();
  for (std::size_t t = 0; t < frames; ++t) {
    std::this_thread::sleep_until(start + std::chrono::duration<double>(static_cast<double>(t) / fps));
    for (std::size_t k = 0; k < clips.size(); ++k)
      if (t < clips[k].frames())
        sender.send_frame(static_cast<long>(t), static_cast<double>(t) / fps, static_cast<int>(k + 1),
                          clips[k].skeleton, clips[k].frame(t));
    if (progress) progress(static_cast<long>(t + 1), static_cast<long>(frames));
  }
}

}  // namespace chor::generate
