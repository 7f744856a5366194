// The studio's route table: patterns match whole segments into named
// captures, an unknown path is a 404 and a known one with another method a
// 405 that names the methods it takes; traversal in a capture is refused by
// the handler that uses it (here the studio's session and file handlers).
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "serve/routes.hpp"
#include "studio_fixture.hpp"

namespace chor::test {
namespace {

using nlohmann::json;
using serve::Captures;
using serve::match_route;

TEST(StudioRoutes, PatternsMatchWholeSegmentsIntoNamedCaptures) {
  EXPECT_EQ(match_route("/api/status", "/api/status"), Captures{});
  EXPECT_FALSE(match_route("/api/status", "/api/status/"));
  EXPECT_FALSE(match_route("/api/status", "/api/statusx"));
  EXPECT_FALSE(match_route("/api/status", "/api"));
  EXPECT_FALSE(match_route("/api/status", "api/status"));
  EXPECT_FALSE(match_route("/api/status", ""));
  const auto c = match_route("/api/sessions/{name}/{action}", "/api/sessions/duet/choose");
  ASSERT_TRUE(c);
  EXPECT_EQ(*c, (Captures{{"name", "duet"}, {"action", "choose"}}));
  EXPECT_FALSE(match_route("/api/sessions/{name}/{action}", "/api/sessions/duet"));
  EXPECT_FALSE(match_route("/api/sessions/{name}/{action}", "/api/sessions/duet/choose/again"));
  EXPECT_FALSE(match_route("/api/jobs/{id}", "/api/jobs/"));  // a capture is never empty
  EXPECT_FALSE(match_route("/api/sessions/{name}/choose", "/api/sessions//choose"));
  // Captures are the text as it came, "..", "%2e%2e" and bytes that are not UTF-8 included: the handler checks them.
  EXPECT_EQ(match_route("/api/sessions/{name}", "/api/sessions/..")->at("name"), "..");
  EXPECT_EQ(match_route("/api/sessions/{name}", "/api/sessions/%2e%2e")->at("name"), "%2e%2e");
  EXPECT_EQ(match_route("/api/sessions/{name}", "/api/sessions/\xff")->at("name"), "\xff");
  // The rest of the path, slashes and all, possibly empty.
  EXPECT_EQ(match_route("/{file...}", "/")->at("file"), "");
  EXPECT_EQ(match_route("/{file...}", "/three/build/three.module.js")->at("file"), "three/build/three.module.js");
  EXPECT_EQ(match_route("/{file...}", "/a//b/")->at("file"), "a//b/");
  EXPECT_EQ(match_route("/files/{file...}", "/files/")->at("file"), "");
  EXPECT_FALSE(match_route("/files/{file...}", "/files"));
}

// The error a request the table does not answer gets.
serve::HttpError refusal(const serve::RouteTable& table, const serve::Request& request) {
  try {
    table.dispatch(request);
  } catch (const serve::HttpError& e) {
    return e;
  }
  ADD_FAILURE() << request.method << " " << request.path << " was answered";
  return serve::HttpError(200, "answered");
}

TEST(StudioRoutes, DispatchAnswers404And405WithTheMethodsAPathTakes) {
  serve::RouteTable table;
  std::string seen;
  auto handler = [&](const std::string& what) {
    return [&seen, what](const serve::Request&, const Captures& c) {
      seen = what + (c.count("id") ? ":" + c.at("id") : "");
      return serve::Response{};
    };
  };
  table.add("GET", "/api/jobs", handler("list"));
  table.add("GET", "/api/jobs/{id}", handler("status"));
  table.add("DELETE", "/api/jobs/{id}", handler("cancel"));
  EXPECT_EQ(table.dispatch({"GET", "/api/jobs/7", {}, ""}).status, 200);
  EXPECT_EQ(seen, "status:7");
  table.dispatch({"DELETE", "/api/jobs/7", {}, ""});
  EXPECT_EQ(seen, "cancel:7");
  table.dispatch({"GET", "/api/jobs", {}, ""});
  EXPECT_EQ(seen, "list");
  const serve::HttpError wrong_method = refusal(table, {"POST", "/api/jobs/7", {}, ""});
  EXPECT_EQ(wrong_method.status(), 405);
  EXPECT_EQ(wrong_method.allow(), "GET, DELETE");
  const serve::HttpError unknown = refusal(table, {"GET", "/api/jobs/7/again", {}, ""});
  EXPECT_EQ(unknown.status(), 404);
  EXPECT_EQ(unknown.allow(), "");
  EXPECT_NE(std::string(unknown.what()).find("no such endpoint"), std::string::npos) << unknown.what();
}

TEST(StudioRoutes, RefusesPatternsThatAreNotWholeSegments) {
  serve::RouteTable table;
  auto none = [](const serve::Request&, const Captures&) { return serve::Response{}; };
  EXPECT_THROW(table.add("GET", "api/status", none), std::invalid_argument);
  EXPECT_THROW(table.add("GET", "/api/x{id}", none), std::invalid_argument);
  EXPECT_THROW(table.add("GET", "/api/{id", none), std::invalid_argument);
  EXPECT_THROW(table.add("GET", "/api/{}", none), std::invalid_argument);
  EXPECT_THROW(table.add("GET", "/api/{rest...}/more", none), std::invalid_argument);
  EXPECT_NO_THROW(table.add("GET", "/api/{id}/{rest...}", none));
}

using StudioRouting = StudioFixture;

void expect_answer(const serve::Response& r, int status, const std::string& allow, const std::string& words = "") {
  EXPECT_EQ(r.status, status) << r.body;
  EXPECT_EQ(r.allow, allow) << r.body;
  const json j = r.json();
  ASSERT_TRUE(j.is_object() && j.contains("error")) << r.body;
  EXPECT_NE(j["error"].get<std::string>().find(words), std::string::npos) << j["error"];
}

// Every endpoint with a method it does not take, and paths it does not know.
TEST_F(StudioRouting, AnswersEveryEndpointsOtherMethodsWith405) {
  const serve::Request del{"DELETE", "/api/sessions", {}, ""};
  expect_answer(studio->handle(del), 405, "GET, POST", "only GET, POST");
  expect_answer(studio->handle(post("/api/status", std::string())), 405, "GET");
  expect_answer(studio->handle(post("/api/jobs/3", std::string())), 405, "GET, DELETE");
  expect_answer(studio->handle(get("/api/generate")), 405, "POST");
  expect_answer(studio->handle(get("/api/sessions/duet/continue")), 405, "POST");
  expect_answer(studio->handle(post("/api/sessions/duet", std::string())), 405, "GET");
  expect_answer(studio->handle(post("/index.html", std::string())), 405, "GET");
  expect_answer(studio->handle({"DELETE", "/", {}, ""}), 405, "GET");
  // A session action that is not in the table, and paths past the table's.
  expect_answer(studio->handle(post("/api/sessions/duet/dance", std::string("{}"))), 404, "", "no such endpoint");
  expect_answer(studio->handle(get("/api/sessions/duet/choose/2")), 404, "", "no such endpoint");
  expect_answer(studio->handle(get("/api/status/")), 404, "", "no such endpoint");
  expect_answer(studio->handle(get("/api/")), 404, "", "no such endpoint");
}

// The studio sees paths decoded by the server: "%2e%2e" reaching it is a name
// with percent signs, which no check lets through either.
TEST_F(StudioRouting, RefusesTraversalInEveryCapture) {
  expect_answer(studio->handle(get("/api/sessions/..")), 400, "", "session name");
  expect_answer(studio->handle(get("/api/sessions/%2e%2e")), 400, "", "session name");
  expect_answer(studio->handle(post("/api/sessions/../choose", json{{"part", "B1"}, {"variation", 1}})), 400, "",
                "session name");
  expect_answer(studio->handle(post("/api/sessions/%2e%2e/add", json::object())), 400, "", "session name");
  expect_answer(studio->handle(get("/api/jobs/..")), 400, "", "id");
  expect_answer(studio->handle(get("/../index.html")), 400, "", "'..'");
  expect_answer(studio->handle(get("/three/build/../../../index.html")), 400, "", "'..'");
  expect_answer(studio->handle(get("/%2e%2e/index.html")), 404, "", "not found");
  expect_answer(studio->handle(get("/api/clip", {{"path", "cmu-dance/%2e%2e/cmu-dance/salsa/01.bvh"}})), 404, "",
                "does not exist");
  expect_answer(studio->handle(get("/api/export", {{"session", "../../etc"}})), 400, "", "session name");
}

}  // namespace
}  // namespace chor::test
