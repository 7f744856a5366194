#include "serve/routes.hpp"

#include <algorithm>
#include <stdexcept>

#include <fmt/format.h>

namespace chor::serve {

namespace {

// "/a/{b}/c" -> {"a", "{b}", "c"}; "/" -> {""}.
std::vector<std::string_view> segments(std::string_view path) {
  std::vector<std::string_view> out;
  path.remove_prefix(1);
  for (;;) {
    const std::size_t slash = path.find('/');
    out.push_back(path.substr(0, slash));
    if (slash == std::string_view::npos) return out;
    path.remove_prefix(slash + 1);
  }
}

bool is_capture(std::string_view segment) {
  return segment.size() > 2 && segment.front() == '{' && segment.back() == '}';
}
bool is_rest(std::string_view segment) { return is_capture(segment) && segment.ends_with("...}"); }
std::string capture_name(std::string_view segment) {
  segment = segment.substr(1, segment.size() - 2);
  if (segment.ends_with("...")) segment.remove_suffix(3);
  return std::string(segment);
}

}  // namespace

std::optional<Captures> match_route(std::string_view pattern, std::string_view path) {
  if (path.empty() || path.front() != '/') return std::nullopt;
  const std::vector<std::string_view> want = segments(pattern);
  Captures captures;
  std::size_t at = 1;  // where the path's next segment starts
  for (std::size_t i = 0; i < want.size(); ++i) {
    if (at > path.size()) return std::nullopt;  // the path has fewer segments
    if (is_rest(want[i])) {
      captures[capture_name(want[i])] = std::string(path.substr(at));
      return captures;
    }
    const std::size_t slash = std::min(path.find('/', at), path.size());
    const std::string_view got = path.substr(at, slash - at);
    if (is_capture(want[i])) {
      if (got.empty()) return std::nullopt;
      captures[capture_name(want[i])] = std::string(got);
    } else if (got != want[i]) {
      return std::nullopt;
    }
    at = slash + 1;
  }
  if (at <= path.size()) return std::nullopt;  // the path has more segments
  return captures;
}

void RouteTable::add(std::string method, std::string pattern, Handler handler) {
  if (pattern.empty() || pattern.front() != '/') throw std::invalid_argument("route " + pattern + ": must start with /");
  const std::vector<std::string_view> parts = segments(pattern);
  for (std::size_t i = 0; i < parts.size(); ++i) {
    const bool brace = parts[i].find_first_of("{}") != std::string_view::npos;
    if (brace && (!is_capture(parts[i]) || capture_name(parts[i]).empty()))
      throw std::invalid_argument("route " + pattern + ": a capture is a whole segment, {name} or {name...}");
    if (is_rest(parts[i]) && i + 1 != parts.size())
      throw std::invalid_argument("route " + pattern + ": {name...} must be the last segment");
  }
  routes_.push_back({std::move(method), std::move(pattern), std::move(handler)});
}

Response RouteTable::dispatch(const Request& request) const {
  std::vector<std::string> allowed;
  for (const Route& route : routes_) {
    std::optional<Captures> captures = match_route(route.pattern, request.path);
    if (!captures) continue;
    if (route.method == request.method) return route.handler(request, *captures);
    if (std::find(allowed.begin(), allowed.end(), route.method) == allowed.end()) allowed.push_back(route.method);
  }
  if (!allowed.empty()) {
    const std::string allow = fmt::format("{}", fmt::join(allowed, ", "));
    throw HttpError(405, fmt::format("{} {}: only {} here", request.method, request.path, allow), allow);
  }
  throw HttpError(404, fmt::format("{} {}: no such endpoint", request.method, request.path));
}

}  // namespace chor::serve
