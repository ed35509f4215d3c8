#include "firmware/fmath.hpp"

#include <gtest/gtest.h>

#include <array>
#include <bit>
#include <cmath>
#include <cstdint>

namespace fm = swarm::fw::fm;

TEST(Fmath, SinCosMatchLibmWithinFewUlps) {
  double worst_s = 0, worst_c = 0;
  for (int i = -400000; i <= 400000; ++i) {
    const float a = static_cast<float>(i) * 2.5e-5f * 4.0f;  // -40 .. 40 rad
    worst_s = std::fmax(worst_s, std::fabs(fm::sin(a) - std::sin(static_cast<double>(a))));
    worst_c = std::fmax(worst_c, std::fabs(fm::cos(a) - std::cos(static_cast<double>(a))));
  }
  EXPECT_LT(worst_s, 4e-7);
  EXPECT_LT(worst_c, 4e-7);
}

// The range sensor's beam directions are a table made at compile time
// (firmware/src/beam_geometry.hpp). That is exact only if the compiler folds fm::sin and
// fm::cos to the bits they compute at run time: checked at every half degree and at
// arguments that need the wrap to [-pi, pi], bit for bit.
namespace {
constexpr std::size_t kFolded = 2 * 1441;
constexpr float folded_angle(std::size_t i) {
  const float deg = -720.0f + 0.5f * static_cast<float>(i / 2);
  return (i % 2 == 0 ? deg : deg + 0.123f) * swarm::fw::fm::kRadPerDeg;
}
constexpr std::array<std::array<float, 2>, kFolded> kFoldedSinCos = [] {
  std::array<std::array<float, 2>, kFolded> t{};
  for (std::size_t i = 0; i < kFolded; ++i)
    t[i] = {fm::sin(folded_angle(i)), fm::cos(folded_angle(i))};
  return t;
}();
}  // namespace

TEST(Fmath, SinCosFoldedAtCompileTimeAreTheRunTimeBits) {
  for (std::size_t i = 0; i < kFolded; ++i) {
    volatile std::size_t vi = i;  // keeps the run-time calls from being folded too
    const float a = folded_angle(vi);
    ASSERT_EQ(std::bit_cast<std::uint32_t>(fm::sin(a)),
              std::bit_cast<std::uint32_t>(kFoldedSinCos[i][0]))
        << a;
    ASSERT_EQ(std::bit_cast<std::uint32_t>(fm::cos(a)),
              std::bit_cast<std::uint32_t>(kFoldedSinCos[i][1]))
        << a;
  }
}

// cos_sin is the two calls in one: the same bits, in every quadrant, beyond +-pi, at the
// quadrant boundaries and for the degenerate inputs wrap_pi answers.
TEST(Fmath, CosSinIsCosAndSinBitForBit) {
  const auto same = [](float a) {
    const fm::CosSin cs = fm::cos_sin(a);
    ASSERT_EQ(std::bit_cast<std::uint32_t>(cs.cos), std::bit_cast<std::uint32_t>(fm::cos(a))) << a;
    ASSERT_EQ(std::bit_cast<std::uint32_t>(cs.sin), std::bit_cast<std::uint32_t>(fm::sin(a))) << a;
  };
  for (float a = -40.0f; a < 40.0f; a += 0.00731f) same(a);
  for (int q = -8; q <= 8; ++q) {
    const float b = static_cast<float>(q) * fm::kHalfPi;
    same(b);
    same(std::nextafter(b, -100.0f));
    same(std::nextafter(b, 100.0f));
  }
  same(0.0f);
  same(-0.0f);
  same(1.0e6f);
  same(std::nanf(""));
}

TEST(Fmath, Atan2AllQuadrantsAndAxes) {
  double worst = 0;
  for (int i = -300; i <= 300; ++i) {
    for (int j = -300; j <= 300; ++j) {
      const float y = static_cast<float>(i) * 0.37f, x = static_cast<float>(j) * 0.41f;
      worst = std::fmax(worst, std::fabs(fm::atan2(y, x) - std::atan2(static_cast<double>(y),
                                                                      static_cast<double>(x))));
    }
  }
  EXPECT_LT(worst, 5e-7);
  EXPECT_EQ(fm::atan2(0.0f, 0.0f), 0.0f);
  EXPECT_NEAR(fm::atan2(1.0f, 0.0f), fm::kHalfPi, 1e-7);
  EXPECT_NEAR(fm::atan2(-1.0f, 0.0f), -fm::kHalfPi, 1e-7);
  EXPECT_NEAR(fm::atan2(0.0f, -1.0f), fm::kPi, 1e-7);
}

TEST(Fmath, WrapPiAndDegenerateInputs) {
  EXPECT_NEAR(std::fabs(fm::wrap_pi(3.0f * fm::kPi)), fm::kPi, 1e-5);  // +pi and -pi alike
  EXPECT_NEAR(fm::wrap_pi(-2.5f * fm::kPi), -0.5f * fm::kPi, 1e-5);
  EXPECT_EQ(fm::wrap_pi(NAN), 0.0f);
  EXPECT_EQ(fm::wrap_pi(1e9f), 0.0f);
  EXPECT_EQ(fm::sqrt(-1.0f), 0.0f);
  EXPECT_EQ(fm::sqrt(4.0f), 2.0f);
  EXPECT_EQ(fm::round_to_int(-2.5f), -3);
  EXPECT_EQ(fm::round_to_int(2.5f), 3);
}

// Relative error of fm::exp against the double-precision exponential, over the whole finite
// range and densely around 0, where the reduction leaves r = x.
TEST(Fmath, ExpMatchesLibmWithinFewUlps) {
  double worst = 0;
  for (int i = -870000; i <= 887000; ++i) {
    const float x = static_cast<float>(i) * 1.0e-4f;  // -87 .. 88.7
    const double ref = std::exp(static_cast<double>(x));
    worst = std::fmax(worst, std::fabs(static_cast<double>(fm::exp(x)) - ref) / ref);
  }
  for (int i = -100000; i <= 100000; ++i) {
    const float x = static_cast<float>(i) * 1.0e-6f;
    const double ref = std::exp(static_cast<double>(x));
    worst = std::fmax(worst, std::fabs(static_cast<double>(fm::exp(x)) - ref) / ref);
  }
  EXPECT_LT(worst, 2.5e-7);  // ~ 2 float ulps
}

TEST(Fmath, ExpEdgesAndSpecialValues) {
  EXPECT_EQ(fm::exp(0.0f), 1.0f);
  EXPECT_EQ(fm::exp(-0.0f), 1.0f);
  EXPECT_TRUE(std::isinf(fm::exp(88.8f)));
  EXPECT_TRUE(std::isinf(fm::exp(1e30f)));
  EXPECT_TRUE(std::isfinite(fm::exp(88.72283f)));
  EXPECT_NEAR(fm::exp(88.72283f) / 3.4028e38, 1.0, 1e-4);
  EXPECT_EQ(fm::exp(-104.0f), 0.0f);
  EXPECT_EQ(fm::exp(-1e30f), 0.0f);
  EXPECT_TRUE(std::isnan(fm::exp(NAN)));
  // Subnormal results: within one subnormal step (their absolute resolution is 1.4e-45).
  for (float x = -103.0f; x < -87.5f; x += 0.37f) {
    EXPECT_NEAR(fm::exp(x), std::exp(static_cast<double>(x)),
                1.5e-45 + 3e-7 * std::exp(static_cast<double>(x)))
        << x;
  }
  // exp is monotonic: consecutive floats never decrease.
  float prev = fm::exp(-5.0f);
  for (float x = std::nextafter(-5.0f, 0.0f); x < -4.99f; x = std::nextafter(x, 0.0f)) {
    const float e = fm::exp(x);
    ASSERT_GE(e, prev) << x;
    prev = e;
  }
}

TEST(Fmath, LogMatchesLibmWithinFewUlps) {
  // Absolute error near 1 (where ln x -> 0) and relative error elsewhere, over every binade
  // from the subnormals to the largest float.
  double worst_rel = 0, worst_abs = 0;
  for (int e = -149; e <= 127; ++e) {
    for (int i = 0; i < 4096; ++i) {
      const float x = std::ldexp(1.0f + static_cast<float>(i) / 4096.0f, e);
      if (!(x > 0.0f) || std::isinf(x)) continue;
      const double ref = std::log(static_cast<double>(x));
      const double err = std::fabs(static_cast<double>(fm::log(x)) - ref);
      if (std::fabs(ref) > 0.5) {
        worst_rel = std::fmax(worst_rel, err / std::fabs(ref));
      } else {
        worst_abs = std::fmax(worst_abs, err);
      }
    }
  }
  for (int i = -100000; i <= 100000; ++i) {  // densely around 1
    const float x = 1.0f + static_cast<float>(i) * 2.0e-6f;
    const double ref = std::log(static_cast<double>(x));
    const double err = std::fabs(static_cast<double>(fm::log(x)) - ref);
    worst_rel = std::fmax(worst_rel, ref == 0.0 ? err : err / std::fabs(ref));
  }
  EXPECT_LT(worst_rel, 2.5e-7);
  EXPECT_LT(worst_abs, 6e-8);
}

TEST(Fmath, LogEdgesAndSpecialValues) {
  EXPECT_EQ(fm::log(1.0f), 0.0f);
  EXPECT_NEAR(fm::log(2.0f), 0.693147180559945, 6e-8);
  EXPECT_TRUE(std::isinf(fm::log(0.0f)) && fm::log(0.0f) < 0.0f);
  EXPECT_TRUE(std::isinf(fm::log(INFINITY)) && fm::log(INFINITY) > 0.0f);
  EXPECT_TRUE(std::isnan(fm::log(-1.0f)));
  EXPECT_TRUE(std::isnan(fm::log(NAN)));
  EXPECT_NEAR(fm::log(1.4e-45f), std::log(static_cast<double>(1.4e-45f)), 1e-5);  // 2^-149
  // log inverts exp to a few ulps.
  for (float x = -80.0f; x < 80.0f; x += 0.173f) {
    EXPECT_NEAR(fm::log(fm::exp(x)), x, 1e-6 + 4e-7 * std::fabs(x)) << x;
  }
}
