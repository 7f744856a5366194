#include "common/errors.hpp"

#include <fmt/format.h>

#include "common/utf8.hpp"

namespace chor {

namespace {
std::string format_input_error(const std::string& file, std::size_t line, const std::string& field,
                               const std::string& what) {
  std::string where = line > 0 ? fmt::format("{}:{}", file, line) : file;
  if (field.empty()) return fmt::format("{}: {}", where, what);
  return fmt::format("{}: {}: {}", where, field, what);
}
}  // namespace

InputError::InputError(std::string file, std::size_t line, std::string field, const std::string& what)
    : std::runtime_error(valid_utf8(format_input_error(file, line, field, what))),
      file_(std::move(file)),
      line_(line),
      field_(std::move(field)) {}

ParameterError::ParameterError(const std::string& what) : std::runtime_error(valid_utf8(what)) {}

std::string& error_source() {
  static std::string source = "chor";
  return source;
}

}  // namespace chor
