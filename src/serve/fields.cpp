#include "serve/fields.hpp"

#include <charconv>
#include <cstdint>
#include <system_error>

#include <fmt/format.h>

#include "common/errors.hpp"
#include "common/utf8.hpp"
#include "motion/bvh.hpp"

namespace chor::serve {

using nlohmann::json;

Response json_response(const json& body, int status) {
  return {status, "application/json", body.dump(-1, ' ', false, json::error_handler_t::replace), "", ""};
}

Response error_response(int status, const std::string& message, std::string allow) {
  Response r = json_response({{"error", valid_utf8(message)}}, status);
  r.allow = std::move(allow);
  return r;
}

Response submitted(const std::optional<long>& id) {
  if (!id) throw HttpError(503, "the studio is busy with other jobs; try again when one is done");
  return json_response({{"job", *id}}, 202);
}

// ---------------------------------------------------------------- the query

long whole_number(const std::string& key, std::string_view text, long lo, long hi) {
  long v = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc() || end != text.data() + text.size())
    throw HttpError(400, fmt::format("{}: '{}' is not a whole number", key, text.substr(0, 40)));
  if (v < lo || v > hi) throw HttpError(400, fmt::format("{}: {} is not between {} and {}", key, v, lo, hi));
  return v;
}

long query_long(const Query& query, const std::string& key, long fallback, long lo, long hi) {
  const auto it = query.find(key);
  if (it == query.end() || it->second.empty()) return fallback;
  return whole_number(key, it->second, lo, hi);
}

std::string query_string(const Query& query, const std::string& key) {
  const auto it = query.find(key);
  if (it == query.end() || it->second.empty()) throw HttpError(400, fmt::format("{}: missing", key));
  return it->second;
}

std::string query_or(const Query& query, const std::string& key, const std::string& fallback) {
  const auto it = query.find(key);
  return it == query.end() ? fallback : it->second;
}

// ----------------------------------------------------------------- the body

json parse_body(const std::string& body) {
  if (body.empty()) return json::object();
  try {
    json j = json::parse(body);
    if (!j.is_object()) throw HttpError(400, "the body must be a JSON object");
    return j;
  } catch (const json::parse_error& e) {
    throw HttpError(400, fmt::format("the body is not valid JSON: {}", e.what()));
  }
}

const json* field(const json& j, const char* key) {
  if (!j.is_object()) throw HttpError(400, "the body must be a JSON object");
  const auto it = j.find(key);
  return it == j.end() || it->is_null() ? nullptr : &*it;
}

long int_field(const json& j, const char* key, std::optional<long> fallback, long lo, long hi) {
  const json* v = field(j, key);
  if (!v) {
    if (!fallback) throw HttpError(400, fmt::format("{}: missing", key));
    return *fallback;
  }
  if (!v->is_number_integer() && !v->is_number_unsigned())
    throw HttpError(400, fmt::format("{}: {} is not a whole number", key, v->dump().substr(0, 40)));
  if (v->is_number_unsigned() && v->get<std::uint64_t>() > static_cast<std::uint64_t>(hi))
    throw HttpError(400, fmt::format("{}: {} is not between {} and {}", key, v->dump(), lo, hi));
  const long x = v->get<long>();
  if (x < lo || x > hi) throw HttpError(400, fmt::format("{}: {} is not between {} and {}", key, x, lo, hi));
  return x;
}

double number_field(const json& j, const char* key, double fallback, double lo, double hi) {
  const json* v = field(j, key);
  if (!v) return fallback;
  if (!v->is_number()) throw HttpError(400, fmt::format("{}: {} is not a number", key, v->dump().substr(0, 40)));
  const double x = v->get<double>();
  if (!(x >= lo && x <= hi)) throw HttpError(400, fmt::format("{}: {} is not between {:g} and {:g}", key, x, lo, hi));
  return x;
}

bool bool_field(const json& j, const char* key, bool fallback) {
  const json* v = field(j, key);
  if (!v) return fallback;
  if (!v->is_boolean()) throw HttpError(400, fmt::format("{}: {} is not true or false", key, v->dump().substr(0, 40)));
  return v->get<bool>();
}

std::string string_field(const json& j, const char* key) {
  const json* v = field(j, key);
  if (!v || !v->is_string() || v->get<std::string>().empty())
    throw HttpError(400, fmt::format("{}: missing (a string)", key));
  return v->get<std::string>();
}

// ----------------------------------------------------------------- units

std::string checked_units(const std::string& units) {
  try {
    (void)metres_per_unit(units);
  } catch (const ParameterError&) {
    throw HttpError(400, fmt::format("units: '{}' is not a length unit (use m, cm, mm, in or ft)", units.substr(0, 20)));
  }
  return units;
}

std::string units_field(const json& j, const std::string& fallback) {
  const json* v = field(j, "units");
  if (!v) return fallback;
  if (!v->is_string()) throw HttpError(400, fmt::format("units: {} is not a string like \"cm\"", v->dump().substr(0, 40)));
  return checked_units(v->get<std::string>());
}

}  // namespace chor::serve
