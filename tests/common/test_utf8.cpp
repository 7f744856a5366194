#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/errors.hpp"
#include "common/utf8.hpp"

namespace chor {
namespace {

const std::string kReplacement = "\xEF\xBF\xBD";

TEST(Utf8, ValidTextIsUnchanged) {
  for (const std::string text : {"", "plain", "caf\xC3\xA9", "\xE2\x82\xAC", "\xF0\x9F\x92\x83", "\xF4\x8F\xBF\xBF"})
    EXPECT_EQ(valid_utf8(text), text);
}

TEST(Utf8, EveryBadByteBecomesOneReplacement) {
  EXPECT_EQ(valid_utf8("\xFF\xFE"), kReplacement + kReplacement);
  EXPECT_EQ(valid_utf8("a\xC3"), "a" + kReplacement) << "a sequence cut short";
  EXPECT_EQ(valid_utf8("\xC0\xAF"), kReplacement + kReplacement) << "an overlong '/'";
  EXPECT_EQ(valid_utf8("\xED\xA0\x80"), kReplacement + kReplacement + kReplacement) << "a surrogate";
  EXPECT_EQ(valid_utf8("\xF4\x90\x80\x80"), kReplacement + kReplacement + kReplacement + kReplacement)
      << "past U+10FFFF";
  EXPECT_EQ(valid_utf8("\xE2\x82x"), kReplacement + kReplacement + "x");
}

// Error texts built from input can always be written as JSON.
TEST(Utf8, ErrorMessagesAreValidUtf8) {
  const InputError input("clip\xFF.bvh", 3, "joint \xC3", "bad \xFE");
  EXPECT_NO_THROW((void)nlohmann::json(input.what()).dump());
  EXPECT_EQ(std::string(input.what()), "clip" + kReplacement + ".bvh:3: joint " + kReplacement + ": bad " + kReplacement);
  EXPECT_NO_THROW((void)nlohmann::json(ParameterError("--prime \xFF").what()).dump());
}

}  // namespace
}  // namespace chor
