// The studio behind its real HTTP server on 127.0.0.1 (an ephemeral port), and
// cpp-httplib clients to talk to it: the HTTP tests and the soak test.
#pragma once
#include <chrono>
#include <memory>
#include <thread>

#include <httplib.h>

#include <gtest/gtest.h>

#include "serve/server.hpp"
#include "studio_fixture.hpp"

namespace chor::test {

struct ServeHttp : StudioFixture {
  std::unique_ptr<serve::Server> server;
  std::thread thread;
  int port = 0;

  void SetUp() override {
    StudioFixture::SetUp();
    server = std::make_unique<serve::Server>(*studio);
    port = server->bind("127.0.0.1", 0);
    thread = std::thread([this] { server->run(); });
    // Waits for the listener, for at most a minute (a loaded machine can delay its thread for seconds).
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (!server->running() && std::chrono::steady_clock::now() < deadline)
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    ASSERT_TRUE(server->running()) << "the server did not start listening within a minute";
  }
  void TearDown() override {
    server->stop();
    thread.join();
  }
  httplib::Client client() const {
    httplib::Client c("127.0.0.1", port);
    c.set_read_timeout(30, 0);
    return c;
  }
};

}  // namespace chor::test
