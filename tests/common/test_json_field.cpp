#include <cstddef>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/errors.hpp"
#include "common/json_field.hpp"

namespace chor {
namespace {

using nlohmann::json;

// The field named in the error of reading `key` of `j` as a T, or "" when it reads.
template <typename T>
std::string refused_field(const json& j, const char* key) {
  try {
    (void)json_field<T>(j, key, "config.json");
    return "";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "config.json");
    return e.field();
  }
}

// nlohmann alone would read -1 as 2^64 - 1, 2^40 as 0 in an int, and 1.5 as 1.
TEST(JsonField, RefusesIntegersThatWouldWrapOrBeCut) {
  const json j = json::parse(R"({"neg": -1, "big": 1099511627776, "half": 1.5, "text": "7", "ok": 7, "flag": true})");
  EXPECT_EQ(refused_field<std::size_t>(j, "neg"), "neg");
  EXPECT_EQ(refused_field<unsigned>(j, "neg"), "neg");
  EXPECT_EQ(refused_field<int>(j, "big"), "big");
  EXPECT_EQ(refused_field<int>(j, "half"), "half");
  EXPECT_EQ(refused_field<long>(j, "text"), "text");
  EXPECT_EQ(refused_field<int>(j, "missing"), "missing");
  EXPECT_EQ(refused_field<int>(j, "flag"), "flag");
  EXPECT_EQ(json_field<int>(j, "ok", "config.json"), 7);
  EXPECT_EQ(json_field<long>(j, "neg", "config.json"), -1);
  EXPECT_EQ(json_field<long>(j, "big", "config.json"), 1099511627776L);
  EXPECT_EQ(json_field<double>(j, "half", "config.json"), 1.5);
  EXPECT_EQ(json_field<bool>(j, "flag", "config.json"), true);
  // Signed values built in code, not parsed, are range-checked too.
  EXPECT_EQ(refused_field<int>(json{{"v", static_cast<std::int64_t>(1) << 40}}, "v"), "v");
  EXPECT_EQ(refused_field<unsigned>(json{{"v", static_cast<std::int64_t>(-3)}}, "v"), "v");
}

}  // namespace
}  // namespace chor
