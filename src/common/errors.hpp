// Errors that reach the user. Every message names where the problem is
// (file, line, field) so that a bad recording can be found and fixed, and is
// valid UTF-8 whatever bytes the input held (valid_utf8).
#pragma once
#include <cstddef>
#include <stdexcept>
#include <string>

namespace chor {

// A problem with data read from a file: "FILE:LINE: FIELD: WHAT".
// line 0 means "the file as a whole"; an empty field is left out.
class InputError : public std::runtime_error {
 public:
  InputError(std::string file, std::size_t line, std::string field, const std::string& what);

  const std::string& file() const { return file_; }
  std::size_t line() const { return line_; }
  const std::string& field() const { return field_; }

 private:
  std::string file_;
  std::size_t line_;
  std::string field_;
};

// A bad parameter given by the user (a flag value, an option combination).
class ParameterError : public std::runtime_error {
 public:
  explicit ParameterError(const std::string& what);
};

// Who reports errors: "chor", or for one rank of a data-parallel job "chor
// (rank 1 of 4 on node2)". main() prints "<source>: error: <message>".
std::string& error_source();

}  // namespace chor
