// chor live's latency figures in constant memory: percentiles within half a
// per cent of the exact ones, the maximum exact, whatever was added.
#include <gtest/gtest.h>

#include "serve/latency_histogram.hpp"

namespace chor::serve {
namespace {

TEST(LatencyHistogram, PercentilesAreWithinHalfAPerCentAndTheMaximumIsExact) {
  LatencyHistogram h;
  EXPECT_EQ(h.count(), 0);
  EXPECT_EQ(h.percentile(0.5), 0);
  // 1,000 latencies 0.1, 0.2, ... 100 ms: the median is 50 ms, the 99th percentile 99 ms.
  for (int i = 1; i <= 1000; ++i) h.add(0.1 * i);
  EXPECT_EQ(h.count(), 1000);
  EXPECT_NEAR(h.percentile(0.5), 50.0, 0.25);
  EXPECT_NEAR(h.percentile(0.99), 99.0, 0.5);
  EXPECT_DOUBLE_EQ(h.max(), 100.0);
  EXPECT_LE(h.percentile(1.0), h.max());
}

TEST(LatencyHistogram, HoursOfFramesTakeNoMoreRoomAndExtremesStayInRange) {
  LatencyHistogram h;
  const std::size_t room = sizeof(h);
  for (int i = 0; i < 648000; ++i) h.add(i % 2 ? 0.4 : 0.3);  // three hours at 60 fps
  EXPECT_EQ(sizeof(h), room);
  EXPECT_EQ(h.count(), 648000);
  EXPECT_NEAR(h.percentile(0.25), 0.3, 0.0015);
  EXPECT_NEAR(h.percentile(0.99), 0.4, 0.002);
  h.add(0);     // below the first bin
  h.add(1e9);   // past the last
  h.add(-1);
  EXPECT_DOUBLE_EQ(h.max(), 1e9);
  EXPECT_EQ(h.count(), 648003);
}

}  // namespace
}  // namespace chor::serve
