// Text built from input (file names, joint names, query values, bytes a
// parser quotes) may not be UTF-8, and a JSON writer refuses such text. Every
// error message passes through valid_utf8, so it can always be printed and
// sent.
#pragma once
#include <string>
#include <string_view>

namespace chor {

// `text` with every byte that does not begin a well-formed UTF-8 sequence
// (RFC 3629: no overlong forms, no surrogates, nothing past U+10FFFF)
// replaced by U+FFFD; valid text is returned unchanged.
std::string valid_utf8(std::string_view text);

}  // namespace chor
