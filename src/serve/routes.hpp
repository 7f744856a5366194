// The studio's routes as one table of (method, pattern, handler), so that what
// the studio answers reads at a glance (the studio used to dispatch on
// hand-counted substr offsets). A pattern is a path whose segments are literal
// or a capture: "{name}" takes one non-empty segment, "{name...}" (last only)
// takes the rest of the path, slashes included, possibly empty. Captures are
// the raw decoded text: each handler checks its own (a session name, a job id,
// a file path), so ".." is refused where it would be used, with that field's
// message. Each concern's handler object (studio.hpp) adds its own routes.
#pragma once
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "serve/http.hpp"

namespace chor::serve {

using Captures = std::map<std::string, std::string, std::less<>>;
using Handler = std::function<Response(const Request&, const Captures&)>;

// `object`'s member function `method` (a Response of (Request, Captures)) as
// a route's handler. The object must outlive the table.
template <class Object, class Method>
Handler member_handler(Object& object, Method method) {
  return [&object, method](const Request& q, const Captures& c) { return std::invoke(method, object, q, c); };
}

// The captures of `path` if it matches `pattern`, else none.
std::optional<Captures> match_route(std::string_view pattern, std::string_view path);

class RouteTable {
 public:
  // std::invalid_argument for a pattern that is not "/..." or has an unclosed
  // or misplaced capture (a programming error, found by the first request's test).
  void add(std::string method, std::string pattern, Handler handler);

  // The first route matching the path and method answers. HttpError 404 when
  // no pattern matches the path, 405 (with the methods that do, for Allow)
  // when some do but not for this method.
  Response dispatch(const Request& request) const;

 private:
  struct Route {
    std::string method, pattern;
    Handler handler;
  };
  std::vector<Route> routes_;
};

}  // namespace chor::serve
