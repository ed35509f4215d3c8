// The streaming follow-distance statistics against the exact ones (the whole series kept and
// sorted, quantiles interpolated as numpy does): min, max, mean and count exact, quantiles
// within the stated relative accuracy.
#include "sim_host/streaming_stats.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

namespace {

using swarm::sim::StreamingStats;

double exact_quantile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (v[hi] - v[lo]) * (pos - static_cast<double>(lo));
}

void expect_matches(const std::vector<double>& v, const StreamingStats& s) {
  ASSERT_EQ(s.count(), v.size());
  EXPECT_EQ(s.min(), *std::min_element(v.begin(), v.end()));
  EXPECT_EQ(s.max(), *std::max_element(v.begin(), v.end()));
  long double sum = 0;
  for (const double x : v) sum += x;
  EXPECT_NEAR(s.mean(), static_cast<double>(sum / v.size()), 1e-12 * (1 + s.max()));
  for (const double q : {0.0, 0.01, 0.25, 0.5, 0.75, 0.9, 0.99, 1.0}) {
    const double e = exact_quantile(v, q);
    const double tol = StreamingStats::kRelativeAccuracy * e + StreamingStats::kSmallest + 1e-12;
    EXPECT_NEAR(s.quantile(q), e, tol) << "q " << q;
  }
}

TEST(StreamingStats, EmptyAndTiny) {
  StreamingStats s;
  EXPECT_EQ(s.count(), 0u);
  EXPECT_EQ(s.quantile(0.5), 0.0);
  s.add(7.25);
  EXPECT_EQ(s.quantile(0.5), 7.25);
  expect_matches({7.25}, s);
  s.add(8.5);
  expect_matches({7.25, 8.5}, s);  // both ranks are min and max: exact
  EXPECT_DOUBLE_EQ(s.quantile(0.5), 0.5 * (7.25 + 8.5));
  s.add(-1.0);  // not a distance: ignored
  s.add(std::nan(""));
  EXPECT_EQ(s.count(), 2u);
}

TEST(StreamingStats, MatchesExactQuantilesOnDistanceLikeSeries) {
  std::mt19937_64 rng(7);
  for (int series = 0; series < 6; ++series) {
    std::vector<double> v;
    StreamingStats s;
    std::uniform_real_distribution<double> uni(3.0, 60.0);
    std::lognormal_distribution<double> logn(2.5, 0.8);
    std::normal_distribution<double> near(7.0, 0.05);  // a queue spacing held closely
    for (int i = 0; i < 20000; ++i) {
      double x = 0;
      switch (series) {
        case 0:
          x = uni(rng);
          break;
        case 1:
          x = logn(rng);
          break;
        case 2:
          x = near(rng);
          break;
        case 3:
          x = (i % 3 == 0) ? 0.0 : uni(rng);
          break;  // with exact zeros
        case 4:
          x = (i < 10000) ? 15.0 : 8.0 + 1e-4 * (i % 7);
          break;  // steps
        default:
          x = 1e-4 * static_cast<double>(i);
          break;  // 0 .. 2 m, below kSmallest too
      }
      v.push_back(x);
      s.add(x);
    }
    SCOPED_TRACE(series);
    expect_matches(v, s);
  }
}

// What the memory does not depend on: the number of values. It depends only on the range.
TEST(StreamingStats, MemoryDependsOnTheRangeNotTheCount) {
  StreamingStats s;
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> uni(3.0, 60.0);
  for (int i = 0; i < 100000; ++i) s.add(uni(rng));
  const std::size_t buckets = s.buckets();
  for (int i = 0; i < 2000000; ++i) s.add(uni(rng));
  EXPECT_EQ(s.buckets(), buckets);
  // ln(60 / 3) / ln(gamma) buckets plus the growth slack on either side.
  const double gamma =
      (1 + StreamingStats::kRelativeAccuracy) / (1 - StreamingStats::kRelativeAccuracy);
  EXPECT_LE(static_cast<double>(buckets), std::log(20.0) / std::log(gamma) + 2 * 256 + 2);
  // The widest range a world of +-5000 m holds: 1 mm to 14.2 km.
  s.add(1e-3);
  s.add(14200.0);
  EXPECT_LE(s.memory_bytes(), 200u * 1024u);
}

}  // namespace
