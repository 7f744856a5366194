// What the studio's handlers take and give, without sockets: a parsed request
// (the server has decoded the path and the query), a response, and the error
// that becomes one. Apart from studio.hpp so that the route table (routes.hpp)
// and its tests need neither the model nor the jobs.
#pragma once
#include <map>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

#include "common/utf8.hpp"

namespace chor::serve {

// An answer other than 200, with the message the client sees. `allow` (a 405's
// "GET, POST") becomes the response's Allow header.
class HttpError : public std::runtime_error {
 public:
  HttpError(int status, const std::string& message, std::string allow = "")
      : std::runtime_error(valid_utf8(message)), status_(status), allow_(std::move(allow)) {}
  int status() const { return status_; }
  const std::string& allow() const { return allow_; }

 private:
  int status_;
  std::string allow_;
};

struct Request {
  std::string method = "GET";  // GET, POST, DELETE
  std::string path = "/";      // without the query: /api/files
  std::map<std::string, std::string> query;
  std::string body;
};

struct Response {
  int status = 200;
  std::string content_type = "application/json";
  std::string body;
  std::string download;  // a file name: the body is sent as an attachment
  std::string allow;     // a 405's methods, sent as the Allow header
  nlohmann::json json() const { return nlohmann::json::parse(body, nullptr, false); }
};

}  // namespace chor::serve
