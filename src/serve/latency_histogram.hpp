// Latencies kept in constant memory: a count per bin 1 % wide, from 1 us to
// 100 s, so that hours of live frames hold what a minute does. Percentiles are
// a bin's middle (within 0.5 % of the exact figure); the maximum is exact.
#pragma once
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

namespace chor::serve {

class LatencyHistogram {
 public:
  void add(double ms) {
    ++counts_[bin_of(ms)];
    ++total_;
    max_ = std::max(max_, ms);
  }
  long count() const { return total_; }
  double max() const { return max_; }
  // The q-th quantile (0 < q <= 1) of what was added; 0 when nothing was.
  double percentile(double q) const {
    const double rank = std::max(1.0, std::ceil(q * static_cast<double>(total_)));
    long seen = 0;
    for (std::size_t b = 0; b < kBins; ++b)
      if ((seen += counts_[b]) >= rank) return std::min(max_, kLowestMs * std::pow(kWidth, static_cast<double>(b) + 0.5));
    return max_;
  }

 private:
  static constexpr double kLowestMs = 1e-3, kWidth = 1.01;
  static constexpr std::size_t kBins = 1852;  // log(1e8) / log(1.01): 1 us to 100 s
  static std::size_t bin_of(double ms) {
    if (!(ms > kLowestMs)) return 0;
    return std::min(kBins - 1, static_cast<std::size_t>(std::log(ms / kLowestMs) / std::log(kWidth)));
  }
  std::array<std::int32_t, kBins> counts_{};
  long total_ = 0;
  double max_ = 0;
};

}  // namespace chor::serve
