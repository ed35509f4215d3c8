#include "sim_host/rng.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

namespace swarm::sim {
namespace {

// The xoshiro256** core against the sequence worked out by hand from the algorithm for the
// state {1, 2, 3, 4}: 11520 = rotl(2 * 5, 7) * 9; the second output reads s[1] = 2 ^ 2 = 0.
TEST(Rng, XoshiroCoreMatchesReferenceSequence) {
  Rng r = Rng::from_state({1, 2, 3, 4});
  EXPECT_EQ(r.next_u64(), 11520u);
  EXPECT_EQ(r.next_u64(), 0u);
  EXPECT_EQ(r.next_u64(), 1509978240u);
  EXPECT_EQ(r.next_u64(), 1215971899390074240u);
  EXPECT_EQ(r.next_u64(), 1216172134540287360u);
  EXPECT_EQ(r.next_u64(), 607988272756665600u);
}

// Seed 0, stream 0 starts splitmix64 at 0, whose first four outputs are the published ones.
TEST(Rng, SeedingIsSplitmix64) {
  Rng seeded(0, 0);
  Rng direct = Rng::from_state(
      {0xe220a8397b1dcdafULL, 0x6e789e6aa1b965f4ULL, 0x06c45d188009454fULL, 0xf88bb8a8724c81ecULL});
  for (int k = 0; k < 8; ++k) EXPECT_EQ(seeded.next_u64(), direct.next_u64()) << k;
}

// Pinned once: any change to seeding or the core changes every recorded run.
TEST(Rng, PinnedOutputsForFixedSeedAndStream) {
  Rng a(1);
  EXPECT_EQ(a.next_u64(), 12966619160104079557u);
  EXPECT_EQ(a.next_u64(), 9600361134598540522u);
  EXPECT_EQ(a.next_u64(), 10590380919521690900u);
  EXPECT_EQ(a.next_u64(), 7218738570589545383u);
  Rng b(42, 7);
  EXPECT_EQ(b.next_u64(), 2469555718114335044u);
  EXPECT_EQ(b.next_u64(), 4020002145566205576u);
  EXPECT_EQ(b.next_u64(), 11390448302126445686u);
  EXPECT_EQ(b.next_u64(), 5418102028250408279u);
}

TEST(Rng, SameSeedAndStreamRepeat) {
  Rng a(123, 4);
  Rng b(123, 4);
  for (int k = 0; k < 100; ++k) ASSERT_EQ(a.next_u64(), b.next_u64());
}

TEST(Rng, DifferentStreamsAndSeedsDiffer) {
  std::vector<std::uint64_t> firsts;
  for (std::uint64_t stream : {0u, 1u, 2u, 1000u, 1001u, 2000u}) {
    firsts.push_back(Rng(1, stream).next_u64());
  }
  firsts.push_back(Rng(2, 0).next_u64());
  for (std::size_t i = 0; i < firsts.size(); ++i) {
    for (std::size_t j = i + 1; j < firsts.size(); ++j) EXPECT_NE(firsts[i], firsts[j]) << i << j;
  }
  // Not merely shifted copies of one sequence either.
  Rng a(1, 1000);
  Rng b(1, 1001);
  std::vector<std::uint64_t> sa;
  std::vector<std::uint64_t> sb;
  for (int k = 0; k < 64; ++k) {
    sa.push_back(a.next_u64());
    sb.push_back(b.next_u64());
  }
  for (std::uint64_t x : sa) {
    for (std::uint64_t y : sb) EXPECT_NE(x, y);
  }
}

TEST(Rng, UniformIsHalfOpenWith53Bits) {
  Rng r(7);
  double sum = 0.0;
  const int n = 100000;
  for (int k = 0; k < n; ++k) {
    const double u = r.uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    // An integer multiple of 2^-53.
    const double scaled = u * 0x1.0p53;
    ASSERT_EQ(scaled, std::floor(scaled));
    sum += u;
  }
  EXPECT_NEAR(sum / n, 0.5, 0.005);
  // The top 53 bits of the raw output, scaled.
  Rng raw(7);
  Rng uni(7);
  EXPECT_EQ(uni.uniform(), static_cast<double>(raw.next_u64() >> 11) / 9007199254740992.0);
}

TEST(Rng, UniformBetweenBounds) {
  Rng r(8);
  for (int k = 0; k < 10000; ++k) {
    const double u = r.uniform(-3.0, 5.0);
    ASSERT_GE(u, -3.0);
    ASSERT_LT(u, 5.0);
  }
}

TEST(Rng, BelowStaysInRangeAndIsUniform) {
  Rng r(9);
  EXPECT_EQ(r.below(0), 0u);
  for (int k = 0; k < 100; ++k) ASSERT_EQ(r.below(1), 0u);
  std::array<int, 6> counts{};
  const int n = 60000;
  for (int k = 0; k < n; ++k) {
    const std::uint64_t v = r.below(6);
    ASSERT_LT(v, 6u);
    ++counts[v];
  }
  for (int c : counts) EXPECT_NEAR(c, n / 6, 500);  // sd ~91
  // n = 3 * 2^62 rejects a quarter of the raw values. Plain r % n would fold that quarter
  // onto [0, 2^62) and put half the results there instead of a third.
  const std::uint64_t big = std::uint64_t{3} << 62;
  int low = 0;
  for (int k = 0; k < 3000; ++k) {
    const std::uint64_t v = r.below(big);
    ASSERT_LT(v, big);
    if (v < (std::uint64_t{1} << 62)) ++low;
  }
  EXPECT_GT(low, 850);  // 1000 expected, sd 26; a biased reduction would give 1500
  EXPECT_LT(low, 1150);
}

TEST(Rng, NormalMomentsOver1e5Samples) {
  Rng r(10, 3);
  const int n = 100000;
  double sum = 0.0;
  double sum2 = 0.0;
  int beyond3 = 0;
  for (int k = 0; k < n; ++k) {
    const double x = r.normal();
    ASSERT_TRUE(std::isfinite(x));
    sum += x;
    sum2 += x * x;
    if (std::abs(x) > 3.0) ++beyond3;
  }
  const double mean = sum / n;
  const double var = sum2 / n - mean * mean;
  EXPECT_NEAR(mean, 0.0, 0.02);   // standard error 0.0032
  EXPECT_NEAR(var, 1.0, 0.03);    // standard error 0.0045
  EXPECT_NEAR(beyond3, 270, 90);  // P(|x| > 3) = 0.0027
}

// Box-Muller yields two values per pair of uniforms; the second is cached, not thrown away.
TEST(Rng, NormalCachesTheSpare) {
  Rng a(11);
  Rng b(11);
  a.normal();
  a.normal();
  b.next_u64();
  b.next_u64();
  EXPECT_EQ(a.next_u64(), b.next_u64());
}

}  // namespace
}  // namespace swarm::sim
