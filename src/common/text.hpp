// Small text helpers shared by the parsers of flags and fields.
#pragma once
#include <string>
#include <string_view>
#include <vector>

namespace chor {

// The pieces of `text` between separators, empty pieces included: "a,,b" is
// {"a", "", "b"}, "" is {""}. Bounded by the text's length.
inline std::vector<std::string> split(std::string_view text, char separator) {
  std::vector<std::string> pieces;
  for (std::size_t start = 0;;) {
    const std::size_t at = text.find(separator, start);
    pieces.emplace_back(text.substr(start, at == std::string_view::npos ? std::string_view::npos : at - start));
    if (at == std::string_view::npos) return pieces;
    start = at + 1;
  }
}

}  // namespace chor
