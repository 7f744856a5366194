// The studio's handlers wired into its two route tables, the dispatch, and
// the one place that turns an exception into an answer. The handlers live by
// concern (studio.hpp lists them).
#include "serve/studio.hpp"

#include <exception>
#include <utility>

#include <fmt/format.h>

#include "common/errors.hpp"
#include "serve/fields.hpp"

namespace chor::serve {

using nlohmann::json;

namespace {

std::optional<model::Model> load_model(const StudioConfig& config) {
  if (config.model.empty()) return std::nullopt;
  return model::load_run(config.model, config.checkpoint);
}

}  // namespace

Studio::Studio(StudioConfig config)
    : config_(std::move(config)),
      data_(config_.data, config_.limits.max_path),
      model_(load_model(config_)),
      vocabulary_(load_studio_vocabulary(config_.vocabulary, config_.checkpoint)),
      primes_(data_, model_, config_.limits),
      assets_(config_.assets, config_.limits.max_path),
      views_(data_, model_, config_.limits),
      generation_(primes_, model_, config_.limits, jobs_),
      job_handlers_(jobs_),
      sessions_(data_.sessions(), primes_, model_, config_.limits, jobs_),
      exports_(data_.sessions(), model_, config_.limits, jobs_),
      live_(model_, config_.limits),
      vocabulary_handlers_(data_, vocabulary_, config_.limits, jobs_) {
  // Every endpoint, in this order. A session's actions are routes like any
  // other: an unknown action is a 404, a known one with another method a 405.
  views_.add_routes(api_routes_);
  generation_.add_routes(api_routes_);
  job_handlers_.add_routes(api_routes_);
  sessions_.add_routes(api_routes_);
  exports_.add_routes(api_routes_);
  live_.add_routes(api_routes_);
  vocabulary_handlers_.add_routes(api_routes_);
  assets_.add_routes(asset_routes_);
}

Studio::~Studio() { jobs_.shutdown(); }

Response Studio::handle(const Request& request) {
  try {
    if (request.body.size() > config_.limits.max_body)
      return error_response(413, fmt::format("the body is over {} bytes", config_.limits.max_body));
    return route(request);
  } catch (const HttpError& e) {
    return error_response(e.status(), e.what(), e.allow());
  } catch (const ParameterError& e) {
    return error_response(400, e.what());
  } catch (const InputError& e) {
    return error_response(400, e.what());
  } catch (const json::exception& e) {
    return error_response(400, fmt::format("bad JSON: {}", e.what()));
  } catch (const std::exception& e) {
    return error_response(500, fmt::format("internal error: {}", e.what()));
  } catch (...) {
    return error_response(500, "internal error");
  }
}

Response Studio::route(const Request& r) const {
  if (r.path.empty() || r.path[0] != '/') throw HttpError(400, "path: must start with /");
  return (r.path.starts_with("/api/") ? api_routes_ : asset_routes_).dispatch(r);
}

}  // namespace chor::serve
