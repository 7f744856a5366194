#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "common/text.hpp"

namespace chor {
namespace {

using Pieces = std::vector<std::string>;

TEST(Text, SplitKeepsEveryPieceEmptyOnesIncluded) {
  EXPECT_EQ(split("bvh,csv,npy", ','), (Pieces{"bvh", "csv", "npy"}));
  EXPECT_EQ(split("a,,b", ','), (Pieces{"a", "", "b"}));
  EXPECT_EQ(split("", ','), (Pieces{""}));
  EXPECT_EQ(split(",", ','), (Pieces{"", ""}));
  EXPECT_EQ(split("0:1,30:1.1,", ','), (Pieces{"0:1", "30:1.1", ""}));
  EXPECT_EQ(split("no separator", ','), (Pieces{"no separator"}));
}

}  // namespace
}  // namespace chor
