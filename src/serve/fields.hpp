// What a client sends, checked: query values and JSON body fields, each
// refused with a 400 that names the field (ranges have upper bounds, types
// are exact). Shared by the studio's handlers (views, generation, sessions,
// exports); the responses they build are here too.
#pragma once
#include <map>
#include <optional>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "serve/http.hpp"

namespace chor::serve {

// A JSON answer; names from the data folders need not be UTF-8 (U+FFFD, never a throw).
Response json_response(const nlohmann::json& body, int status = 200);
Response error_response(int status, const std::string& message, std::string allow = "");
// A job's id with 202, or 503 when none was queued (Jobs::submit's answer).
Response submitted(const std::optional<long>& id);

// `text` as a whole number in [lo, hi]; HttpError 400 naming `key` otherwise.
long whole_number(const std::string& key, std::string_view text, long lo, long hi);

// Query values: `fallback` when the key is absent or empty.
using Query = std::map<std::string, std::string>;
long query_long(const Query& query, const std::string& key, long fallback, long lo, long hi);
std::string query_string(const Query& query, const std::string& key);  // 400 when missing
std::string query_or(const Query& query, const std::string& key, const std::string& fallback);

// The body as a JSON object ({} when empty); 400 for anything else.
nlohmann::json parse_body(const std::string& body);

// A field of a JSON object, null counting as absent; 400 when `j` is not an object.
const nlohmann::json* field(const nlohmann::json& j, const char* key);
long int_field(const nlohmann::json& j, const char* key, std::optional<long> fallback, long lo, long hi);
double number_field(const nlohmann::json& j, const char* key, double fallback, double lo, double hi);
bool bool_field(const nlohmann::json& j, const char* key, bool fallback);
std::string string_field(const nlohmann::json& j, const char* key);  // 400 when missing or empty

// A BVH length unit ("m", "cm", "mm", "in", "ft"); 400 naming "units" for others.
std::string checked_units(const std::string& units);
// A JSON object's "units" field, checked; `fallback` when absent.
std::string units_field(const nlohmann::json& j, const std::string& fallback);

}  // namespace chor::serve
