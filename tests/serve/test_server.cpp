// chor studio over real HTTP on 127.0.0.1 (an ephemeral port): what httplib
// itself must refuse (oversize bodies), malformed requests and traversal
// attempts get answers, and the server keeps answering afterwards.
#include <chrono>
#include <thread>

#include <httplib.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "serve/server.hpp"
#include "studio_fixture.hpp"

namespace chor::test {
namespace {

using nlohmann::json;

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

TEST_F(ServeHttp, AnswersBadRequestsAndKeepsServing) {
  httplib::Client c = client();
  auto r = c.Get("/");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  EXPECT_NE(r->body.find("chor studio"), std::string::npos);

  r = c.Post("/api/generate", std::string(200 * 1024, 'x'), "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 413);

  r = c.Post("/api/sessions", "{\"name\": ", "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 400);
  EXPECT_NE(json::parse(r->body)["error"].get<std::string>().find("not valid JSON"), std::string::npos);

  r = c.Get("/api/clip?path=..%2F..%2Fetc%2Fpasswd");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 400);
  r = c.Get("/api/clip?path=%2Fetc%2Fpasswd");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 400);
  r = c.Get("/../../../../etc/passwd");
  ASSERT_TRUE(r);
  EXPECT_NE(r->status, 200);
  EXPECT_EQ(r->body.find("root:"), std::string::npos);

  r = c.Get("/api/status");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  EXPECT_TRUE(json::parse(r->body)["model"].is_object());
}

}  // namespace
}  // namespace chor::test
