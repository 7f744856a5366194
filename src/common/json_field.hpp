// Reading a typed field of a JSON object, with an InputError naming the file
// and the field when it is missing or of the wrong type.
#pragma once
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "common/errors.hpp"

namespace chor {

template <typename T>
T json_field(const nlohmann::json& j, const char* key, const std::string& file) {
  if (!j.is_object() || !j.contains(key)) throw InputError(file, 0, key, "missing");
  try {
    return j.at(key).get<T>();
  } catch (const nlohmann::json::exception& e) {
    throw InputError(file, 0, key, fmt::format("has the wrong type ({})", e.what()));
  }
}

}  // namespace chor
