// chor studio over real HTTP on 127.0.0.1 (an ephemeral port): what httplib
// itself must refuse (oversize bodies), malformed requests and traversal
// attempts get answers, and the server keeps answering afterwards.
#include <string>

#include <httplib.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "server_fixture.hpp"

namespace chor::test {
namespace {

using nlohmann::json;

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

// The server decodes %2e%2e before the studio sees the path: still refused.
// A known path with another method is a 405 that says which methods it takes.
TEST_F(ServeHttp, RefusesEncodedTraversalAndSaysWhichMethodsAPathTakes) {
  httplib::Client c = client();
  for (const char* path : {"/%2e%2e/%2e%2e/etc/passwd", "/three/build/%2e%2e/%2e%2e/%2e%2e/etc/passwd",
                           "/api/sessions/%2e%2e", "/api/clip?path=cmu-dance%2F%2e%2e%2F%2e%2e%2Fetc%2Fpasswd"}) {
    const auto r = c.Get(path);
    ASSERT_TRUE(r) << path;
    EXPECT_EQ(r->status, 400) << path << ": " << r->body;
    EXPECT_EQ(r->body.find("root:"), std::string::npos) << path;
  }
  auto r = c.Get("/api/sessions/%2E%2E%2F%2E%2E");  // decoded: /api/sessions/../.., which no route takes
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 404) << r->body;
  struct Refused {
    std::string method, path, allow;
  };
  for (const Refused& x : {Refused{"DELETE", "/api/sessions", "GET, POST"}, Refused{"GET", "/api/sessions/duet/choose", "POST"},
                           Refused{"POST", "/index.html", "GET"}}) {
    r = x.method == "GET" ? c.Get(x.path) : x.method == "POST" ? c.Post(x.path, "", "text/plain") : c.Delete(x.path);
    ASSERT_TRUE(r) << x.method << " " << x.path;
    EXPECT_EQ(r->status, 405) << x.method << " " << x.path;
    EXPECT_EQ(r->get_header_value("Allow"), x.allow) << x.method << " " << x.path;
  }
  r = c.Get("/api/nothing");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 404);
  EXPECT_FALSE(r->has_header("Allow"));
}

}  // namespace
}  // namespace chor::test
