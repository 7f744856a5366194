// Reading a typed field of a JSON object, with an InputError naming the file
// and the field when it is missing or of the wrong type.
#pragma once
#include <cstdint>
#include <limits>
#include <string>
#include <type_traits>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "common/errors.hpp"

namespace chor {

// `value` as a T. nlohmann would wrap -1 or 2^40 around and cut 1.5 to 1 for
// an integer type: those are InputErrors too, as is any other wrong type.
template <typename T>
T json_value(const nlohmann::json& value, const std::string& file, const std::string& field) {
  if constexpr (std::is_integral_v<T> && !std::is_same_v<T, bool>) {
    if (!value.is_number_integer())
      throw InputError(file, 0, field, fmt::format("must be an integer, not {}", value.dump()));
    bool fits;
    if (value.is_number_unsigned()) {
      fits = value.get<std::uint64_t>() <= static_cast<std::uint64_t>(std::numeric_limits<T>::max());
    } else {
      const std::int64_t v = value.get<std::int64_t>();
      if constexpr (std::is_signed_v<T>)
        fits = v >= static_cast<std::int64_t>(std::numeric_limits<T>::min()) &&
               v <= static_cast<std::int64_t>(std::numeric_limits<T>::max());
      else
        fits = v >= 0 && static_cast<std::uint64_t>(v) <= static_cast<std::uint64_t>(std::numeric_limits<T>::max());
    }
    if (!fits) throw InputError(file, 0, field, fmt::format("{} is out of range", value.dump()));
  }
  try {
    return value.get<T>();
  } catch (const nlohmann::json::exception& e) {
    throw InputError(file, 0, field, fmt::format("has the wrong type ({})", e.what()));
  }
}

template <typename T>
T json_field(const nlohmann::json& j, const char* key, const std::string& file) {
  if (!j.is_object() || !j.contains(key)) throw InputError(file, 0, key, "missing");
  return json_value<T>(j.at(key), file, key);
}

}  // namespace chor
