// chor's OSC frames received over UDP (osc_receiver.hpp). The socket is our
// own, so that the receiver binds the host asked for and knows each
// datagram's sender; liblo parses the datagram (lo_server_dispatch_data)
// and hands each message of its bundle to one handler.
#include "generate/osc_receiver.hpp"

#include <netdb.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string_view>
#include <unordered_map>

#include <fmt/format.h>
#include <lo/lo.h>

#include "common/errors.hpp"

namespace chor::generate {

namespace {

void quiet_errors(int, const char*, const char*) {}  // counted as malformed instead

// An argument's value: liblo's lo_arg sits at 4-byte alignment inside the
// datagram, so it is copied out rather than read through the 8-byte union.
template <typename T>
T arg_value(const lo_arg* arg) {
  T v;
  std::memcpy(&v, static_cast<const void*>(arg), sizeof v);
  return v;
}

constexpr std::chrono::seconds kReleaseAfter{2};
constexpr float kMaxMetres = 1000;  // a joint farther than this from the origin is no dancer's

}  // namespace

struct OscFrameParser::Impl {
  OscLayout layout = OscLayout::chor;
  lo_server server = nullptr;  // dispatches only: its own socket stays unread
  std::unordered_map<std::string, std::size_t> joint;  // name -> index
  std::string prefix;          // "/chor/vK/"
  std::size_t joints = 0;
  std::string sender;          // whose frames are taken: the stream's (none yet)
  Clock::time_point last_taken;  // when its latest frame was
  // The frame being filled, from its /frame message to its last joint.
  bool open = false, bad = false;
  ReceivedFrame pending;
  std::vector<char> have;
  std::size_t filled = 0;
  bool taken_any = false;
  long last = 0;
  // KinectV2-OSC: the body whose joints are taken, and when the bridge's first frame came.
  std::string body;
  Clock::time_point body_seen, first_arrival;
  Clock::time_point now;  // the datagram being parsed arrived
  // What the handler writes to, during one datagram.
  OscInputCounts* counts = nullptr;
  std::vector<ReceivedFrame>* out = nullptr;
  std::vector<unsigned char> copy;  // the datagram being parsed (liblo swaps its bytes in place)

  void close_frame() {
    if (!open) return;
    open = false;
    if (bad || filled != joints) {
      ++counts->malformed;
    } else if (taken_any && pending.index <= last) {
      ++counts->dropped;
    } else {
      taken_any = true;
      last = pending.index;
      ++counts->frames;
      out->push_back(pending);
    }
  }

  // Joint `j`'s x y z from argv, into the frame being filled.
  void fill(std::size_t j, lo_arg** argv) {
    for (int axis = 0; axis < 3; ++axis) {
      const float v = arg_value<float>(argv[axis]);
      if (!(std::abs(v) <= kMaxMetres)) bad = true;  // not finite, or no body's (a corrupted float)
      pending.positions[j * 3 + static_cast<std::size_t>(axis)] = v;
    }
    have[j] = 1;
  }

  void open_frame() {
    open = true;
    bad = false;
    std::fill(have.begin(), have.end(), 0);
    filled = 0;
  }

  // /bodies/{id}/joints/{name} fff[s], a datagram each; frames numbered and timed as they come.
  void kinect_message(std::string_view path, std::string_view types, lo_arg** argv) {
    constexpr std::string_view kBodies = "/bodies/";
    const std::size_t slash = path.find('/', kBodies.size());
    if (path.substr(0, kBodies.size()) != kBodies || slash == std::string_view::npos)
      return void(++counts->malformed);
    const std::string_view id = path.substr(kBodies.size(), slash - kBodies.size());
    const std::string_view rest = path.substr(slash + 1);
    if (rest.substr(0, 6) == "hands/") return;  // the hands' open or closed state: not a position
    const auto j = rest.substr(0, 7) == "joints/" ? joint.find(std::string(rest.substr(7))) : joint.end();
    if (j == joint.end() || types.substr(0, 3) != "fff" || (types.size() > 3 && types.substr(3) != "s"))
      return void(++counts->malformed);
    if (!body.empty() && id != body) {
      if (now - body_seen < kReleaseAfter) return void(++counts->foreign);
      body.clear();  // its body has left: this one is heard
      open = false;
    }
    if (body.empty()) body = id;
    body_seen = now;
    if (!open) open_frame();
    if (have[j->second]) {  // a joint again before the frame was whole: it was cut short
      ++counts->malformed;
      open_frame();
    }
    fill(j->second, argv);
    if (++filled < joints) return;
    open = false;
    if (bad) return void(++counts->malformed);
    if (counts->frames == 0) first_arrival = now;
    pending.index = counts->frames;
    pending.seconds = std::chrono::duration<double>(now - first_arrival).count();
    pending.arrived = now;
    ++counts->frames;
    out->push_back(pending);
  }

  void message(std::string_view path, std::string_view types, lo_arg** argv) {
    if (layout == OscLayout::kinect_v2_osc) return kinect_message(path, types, argv);
    if (path.substr(0, 7) != "/chor/v") return void(++counts->malformed);
    if (path.substr(0, prefix.size()) != prefix) return;  // another variation
    const std::string_view rest = path.substr(prefix.size());
    if (rest == "frame") {
      if (open) close_frame();  // a frame cut short is malformed
      open = true;
      bad = types != "ifi";
      pending.index = bad ? 0 : arg_value<std::int32_t>(argv[0]);
      pending.seconds = bad ? 0 : arg_value<float>(argv[1]);
      bad = bad || !std::isfinite(pending.seconds) || std::abs(pending.seconds) > 1e9;
      std::fill(have.begin(), have.end(), 0);
      filled = 0;
      return;
    }
    if (!open) return void(++counts->malformed);  // a joint without its frame
    const auto j = rest.substr(0, 6) == "joint/" ? joint.find(std::string(rest.substr(6))) : joint.end();
    if (j == joint.end() || types != "fff" || have[j->second]) {
      bad = true;
      return;
    }
    fill(j->second, argv);
    if (++filled == joints) close_frame();
  }

  static int on_message(const char* path, const char* types, lo_arg** argv, int, lo_message, void* user) {
    static_cast<Impl*>(user)->message(path ? path : "", types ? types : "", argv);
    return 0;
  }
};

OscLayout osc_layout_from_name(const std::string& name, const std::string& option) {
  if (name == "chor") return OscLayout::chor;
  if (name == "kinectv2-osc") return OscLayout::kinect_v2_osc;
  throw ParameterError(fmt::format("{}: '{}' is not an input layout: give chor or kinectv2-osc", option, name));
}

OscFrameParser::OscFrameParser(const Skeleton& skeleton, int variation, OscLayout layout)
    : impl_(std::make_unique<Impl>()) {
  Impl& p = *impl_;
  p.layout = layout;
  p.server = lo_server_new_with_proto(nullptr, LO_UDP, quiet_errors);
  if (!p.server) throw std::runtime_error("OscFrameParser: liblo could not make a server to parse with");
  lo_server_enable_queue(p.server, 0, 1);  // a bundle's timetag does not hold its messages back
  lo_server_add_method(p.server, nullptr, nullptr, Impl::on_message, &p);
  for (std::size_t j = 0; j < skeleton.size(); ++j) p.joint[skeleton.names[j]] = j;
  p.joints = skeleton.size();
  p.prefix = fmt::format("/chor/v{}/", variation);
  p.pending.positions.assign(p.joints * 3, 0.f);
  p.have.assign(p.joints, 0);
}

OscFrameParser::~OscFrameParser() {
  if (impl_ && impl_->server) lo_server_free(impl_->server);
}

void OscFrameParser::datagram(const void* data, std::size_t size, const std::string& sender, Clock::time_point when,
                              std::vector<ReceivedFrame>& out) {
  Impl& p = *impl_;
  // The sender of the frames taken holds the stream while it sends; another is heard once it has been quiet a while.
  if (!p.sender.empty() && sender != p.sender) {
    if (when - p.last_taken < kReleaseAfter) return void(++counts_.foreign);
    p.sender.clear();
    p.taken_any = false;  // a new stream counts its frames from its own start
  }
  const long before = counts_.frames;
  p.counts = &counts_;
  p.out = &out;
  p.pending.arrived = when;
  p.now = when;
  // liblo swaps the bytes in place: a copy keeps the caller's buffer as it was.
  p.copy.assign(static_cast<const unsigned char*>(data), static_cast<const unsigned char*>(data) + size);
  const int used = size > 0 ? lo_server_dispatch_data(p.server, p.copy.data(), p.copy.size()) : -1;
  if (p.layout == OscLayout::kinect_v2_osc) {  // a frame spans datagrams
    if (used < 0) ++counts_.malformed;
  } else {
    if (used < 0 && !p.open) ++counts_.malformed;
    if (used < 0) p.bad = true;
    p.close_frame();  // a frame is one datagram: what is left open is cut short
  }
  if (counts_.frames > before) p.sender = sender, p.last_taken = when;
}

namespace {

struct Bound {
  int fd, port;
};

// [HOST:]PORT -> a bound, non-blocking UDP socket.
Bound bind_listener(const std::string& listen, const std::string& option) {
  const auto bad = [&](const std::string& why) { return ParameterError(fmt::format("{}: '{}' {}", option, listen, why)); };
  const std::size_t colon = listen.rfind(':');
  std::string host = colon == std::string::npos ? "" : listen.substr(0, colon);
  const std::string port = colon == std::string::npos ? listen : listen.substr(colon + 1);
  if (host.size() >= 2 && host.front() == '[' && host.back() == ']') host = host.substr(1, host.size() - 2);
  long number = -1;
  const auto [ptr, ec] = std::from_chars(port.data(), port.data() + port.size(), number);
  if (port.empty() || ec != std::errc() || ptr != port.data() + port.size() || number < 0 || number > 65535)
    throw bad(fmt::format("has port '{}': give [HOST:]PORT, PORT a number from 0 (a free one) to 65535", port));
  addrinfo hints{};
  hints.ai_family = host.empty() ? AF_INET : AF_UNSPEC;
  hints.ai_socktype = SOCK_DGRAM;
  hints.ai_flags = AI_PASSIVE | AI_NUMERICSERV;
  addrinfo* found = nullptr;
  if (const int rc = getaddrinfo(host.empty() ? nullptr : host.c_str(), port.c_str(), &hints, &found); rc != 0)
    throw bad(fmt::format("has a host that does not resolve ({})", gai_strerror(rc)));
  const int fd = socket(found->ai_family, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd < 0 || bind(fd, found->ai_addr, found->ai_addrlen) != 0) {
    const std::string why = std::strerror(errno);
    if (fd >= 0) ::close(fd);
    freeaddrinfo(found);
    throw bad(fmt::format("cannot be listened on ({})", why));
  }
  freeaddrinfo(found);
  sockaddr_storage a{};
  socklen_t size = sizeof a;
  getsockname(fd, reinterpret_cast<sockaddr*>(&a), &size);
  char service[NI_MAXSERV] = "";
  getnameinfo(reinterpret_cast<sockaddr*>(&a), size, nullptr, 0, service, sizeof service, NI_NUMERICSERV);
  return {fd, std::atoi(service)};
}

std::string sender_name(const sockaddr_storage& from, socklen_t size) {
  char host[NI_MAXHOST] = "", service[NI_MAXSERV] = "";
  getnameinfo(reinterpret_cast<const sockaddr*>(&from), size, host, sizeof host, service, sizeof service,
              NI_NUMERICHOST | NI_NUMERICSERV);
  return fmt::format("{}:{}", host, service);
}

constexpr std::size_t kMaxDatagram = 65536;

}  // namespace

OscListener::OscListener(const std::string& listen, const Skeleton& skeleton, std::string option, OscLayout layout)
    : parser_(skeleton, 1, layout), buffer_(kMaxDatagram) {
  const Bound b = bind_listener(listen, option);
  fd_ = b.fd;
  port_ = b.port;
}

OscListener::~OscListener() {
  if (fd_ >= 0) ::close(fd_);
}

std::vector<ReceivedFrame> OscListener::receive(double timeout_s) {
  std::vector<ReceivedFrame> frames;
  pollfd p{fd_, POLLIN, 0};
  if (poll(&p, 1, static_cast<int>(std::max(0.0, timeout_s) * 1000)) <= 0) return frames;
  for (;;) {
    sockaddr_storage from{};
    socklen_t size = sizeof from;
    const ssize_t n = recvfrom(fd_, buffer_.data(), buffer_.size(), 0, reinterpret_cast<sockaddr*>(&from), &size);
    if (n < 0) break;  // nothing more waiting (EAGAIN), or an error UDP reports for an earlier send
    parser_.datagram(buffer_.data(), static_cast<std::size_t>(n), sender_name(from, size), Clock::now(), frames);
  }
  return frames;
}

}  // namespace chor::generate
