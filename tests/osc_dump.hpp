// A real OSC receiver for the tests: liblo's oscdump (liblo-tools, installed by
// scripts/setup.sh) on a free loopback UDP port, its output parsed. A missing
// oscdump fails the test: CI installs it, so a skip would hide a lost check.
#pragma once
#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "test_util.hpp"

extern char** environ;

namespace chor::test {

// A UDP socket on 127.0.0.1:port (0: any free port), or -1 when it is taken.
inline int bind_udp(int port) {
  const int fd = socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
    close(fd);
    return -1;
  }
  return fd;
}

// A loopback UDP port nobody listens on (free when asked).
inline int free_udp_port() {
  const int fd = bind_udp(0);
  sockaddr_in a{};
  socklen_t size = sizeof a;
  getsockname(fd, reinterpret_cast<sockaddr*>(&a), &size);
  close(fd);
  return ntohs(a.sin_port);
}

// One line of oscdump: "TIMETAG ADDRESS TYPES VALUE ...".
struct OscMessage {
  std::string address, types;
  std::vector<double> values;
};

inline const char* kOscdump = "/usr/bin/oscdump";

class OscDump {
 public:
  OscDump() : port_(free_udp_port()) {
    if (access(kOscdump, X_OK) != 0) {
      ADD_FAILURE() << kOscdump << " is missing: install liblo-tools (scripts/setup.sh does)";
      return;
    }
    const std::string out = (dir_.path / "dump.txt").string(), port = std::to_string(port_);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    char* argv[] = {const_cast<char*>(kOscdump), const_cast<char*>("-L"), const_cast<char*>(port.c_str()), nullptr};
    if (posix_spawn(&pid_, kOscdump, &actions, nullptr, argv, environ) != 0) pid_ = -1;
    posix_spawn_file_actions_destroy(&actions);
    wait_until_bound();
  }
  ~OscDump() { stop(); }

  int port() const { return port_; }
  std::string target() const { return "127.0.0.1:" + std::to_string(port_); }
  bool running() const { return pid_ > 0; }

  // Stops oscdump (after a moment for datagrams on their way) and returns what it printed.
  std::vector<OscMessage> stop() {
    if (pid_ > 0) {
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
      kill(pid_, SIGTERM);
      waitpid(pid_, nullptr, 0);
      pid_ = -1;
    }
    std::vector<OscMessage> messages;
    std::ifstream in(dir_.path / "dump.txt");
    for (std::string line; std::getline(in, line);) {
      std::istringstream words(line);
      std::string timetag;
      OscMessage m;
      words >> timetag >> m.address >> m.types;
      for (double v; words >> v;) m.values.push_back(v);
      messages.push_back(std::move(m));
    }
    return messages;
  }

 private:
  // oscdump holds the port once our own bind to it fails.
  void wait_until_bound() {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (pid_ > 0 && std::chrono::steady_clock::now() < deadline) {
      const int fd = bind_udp(port_);
      if (fd < 0) return;
      close(fd);
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    ADD_FAILURE() << "oscdump did not start listening on port " << port_;
  }

  TempDir dir_;
  int port_;
  pid_t pid_ = -1;
};

// A frame that should have arrived: its /chor/vK/frame arguments and positions [joints * 3].
struct SentFrame {
  long index;
  double seconds;
  int variation;
  std::vector<float> positions;
};

// `messages` are `frames`, in order, each its /chor/vK/frame message then one
// /chor/vK/joint/NAME per joint, values within `tolerance` (oscdump prints 6 decimals).
inline void expect_osc_frames(const std::vector<OscMessage>& messages, const std::vector<SentFrame>& frames,
                              const std::vector<std::string>& joints, double tolerance) {
  ASSERT_EQ(messages.size(), frames.size() * (1 + joints.size())) << "every frame's and every joint's message";
  std::size_t i = 0;
  for (const SentFrame& f : frames) {
    const std::string prefix = "/chor/v" + std::to_string(f.variation);
    const OscMessage& head = messages[i++];
    ASSERT_EQ(head.address, prefix + "/frame");
    ASSERT_EQ(head.types, "ifi");
    ASSERT_EQ(head.values.size(), 3u);
    EXPECT_EQ(head.values[0], f.index);
    EXPECT_NEAR(head.values[1], f.seconds, 1e-5) << "frame " << f.index;
    EXPECT_EQ(head.values[2], f.variation);
    for (std::size_t j = 0; j < joints.size(); ++j) {
      const OscMessage& m = messages[i++];
      ASSERT_EQ(m.address, prefix + "/joint/" + joints[j]) << "frame " << f.index;
      ASSERT_EQ(m.types, "fff");
      ASSERT_EQ(m.values.size(), 3u);
      for (std::size_t axis = 0; axis < 3; ++axis)
        EXPECT_NEAR(m.values[axis], f.positions[j * 3 + axis], tolerance)
            << m.address << " frame " << f.index << " axis " << axis;
    }
  }
}

}  // namespace chor::test
