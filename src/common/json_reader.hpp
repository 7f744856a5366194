// Reading a JSON document's fields by their path (parts[2].chosen,
// generations[0].sampling.temperature), each error an InputError naming the
// file and that path: session.json and the settings every manifest records.
#pragma once
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "common/errors.hpp"
#include "common/json_field.hpp"

namespace chor {

struct JsonPathReader {
  std::string file;

  // `path`.KEY, or KEY at the top level.
  static std::string field(const std::string& path, const char* key) {
    return path.empty() ? std::string(key) : path + "." + key;
  }
  [[noreturn]] void fail(const std::string& field, const std::string& what) const {
    throw InputError(file, 0, field, what);
  }
  template <typename T>
  T get(const nlohmann::json& object, const std::string& path, const char* key) const {
    if (!object.is_object() || !object.contains(key)) fail(field(path, key), "missing");
    return json_value<T>(object.at(key), file, field(path, key));
  }
  // `fallback` where a file made before the field has none.
  template <typename T>
  T get_or(const nlohmann::json& object, const std::string& path, const char* key, T fallback) const {
    return object.is_object() && object.contains(key) ? get<T>(object, path, key) : fallback;
  }
  long positive(const nlohmann::json& object, const std::string& path, const char* key) const {
    const long v = get<long>(object, path, key);
    if (v < 1) fail(field(path, key), fmt::format("{} is not a positive count", v));
    return v;
  }
};

}  // namespace chor
