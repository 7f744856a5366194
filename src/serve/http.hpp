// What the studio's handlers take and give, without sockets: a parsed request
// (the server has decoded the path and the query), a response, the error
// that becomes one, and the limits of what a request may ask for. Apart from
// studio.hpp so that the route table (routes.hpp), the handlers and their
// tests need neither the model nor the jobs.
#pragma once
#include <cstddef>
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

// What one request may ask for.
struct Limits {
  std::size_t max_body = 1 << 20;         // bytes of a request body (the server answers 413 above)
  long max_frames = 3600;                 // frames a variation (2 minutes at 30 fps)
  int max_variations = 8;
  std::size_t max_clip_frames = 100000;   // the longest recording the viewer opens
  std::size_t max_listed = 5000;          // files /api/files lists
  std::size_t max_path = 1024;            // characters of a client's path
  std::size_t max_video_frames = 9000;    // frames an MP4 export draws (5 minutes at 30 fps)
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
