// Path security for the studio: every path a client names (a recording, a
// session, a front-end file) is checked component by component, then resolved
// with symlinks and required to stay inside its folder. One place, so that a
// new endpoint cannot forget a check.
#pragma once
#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace chor::serve {

// Splits "a/b/c" into checked components: HttpError 400 naming `what` for an
// empty or over-long path, an absolute one, "." or ".." components, empty
// components, backslashes or control characters.
std::vector<std::string> checked_relative_path(const std::string& text, const std::string& what, std::size_t max_length);

// Canonical `path` (which must exist) if it lies inside `root` (canonical), else none.
std::optional<std::filesystem::path> canonical_inside(const std::filesystem::path& path,
                                                      const std::filesystem::path& root);

}  // namespace chor::serve
