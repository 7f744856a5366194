// splitmix64 is the published generator: corpus splits, the classifier's folds
// and variation seeds stay the same across platforms and releases.
#include "common/splitmix.hpp"

#include <gtest/gtest.h>

namespace chor {
namespace {

constexpr std::uint64_t first_of(std::uint64_t seed) { return splitmix64(seed); }
static_assert(first_of(0) == 0xe220a8397b1dcdafull, "usable at compile time");

TEST(Splitmix, DrawsThePublishedSequence) {
  std::uint64_t state = 1234567;  // splitmix64's widely quoted test vector
  EXPECT_EQ(splitmix64(state), 6457827717110365317ull);
  EXPECT_EQ(splitmix64(state), 3203168211198807973ull);
  EXPECT_EQ(splitmix64(state), 9817491932198370423ull);
  EXPECT_EQ(state, 1234567 + 3 * kSplitmixGamma);
}

TEST(Splitmix, TheFinalizerIsTheGeneratorsOutput) {
  std::uint64_t state = 42;
  EXPECT_EQ(splitmix64(state), splitmix64_mix(42 + kSplitmixGamma));
  EXPECT_NE(splitmix64_mix(1), splitmix64_mix(2));
}

}  // namespace
}  // namespace chor
