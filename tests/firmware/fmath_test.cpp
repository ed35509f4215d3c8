#include "firmware/fmath.hpp"

#include <gtest/gtest.h>

#include <cmath>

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
