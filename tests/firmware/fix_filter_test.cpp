// The fix filter: an ideal fix passes unchanged; a noisy one comes out with the error a Kalman
// filter should leave (its steady-state variance against the closed form of the scalar
// Riccati equation, and the measured error of a simulated flight against that variance);
// a jump restarts it; an invalid fix passes and restarts it.
#include "firmware/fix_filter.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace {

using swarm::fw::FixFilter;
using swarm::hal::LocalizationFix;

LocalizationFix fix_at(float x, float y, float vx, float vy) {
  LocalizationFix f;
  f.x_m = x;
  f.y_m = y;
  f.vx_mps = vx;
  f.vy_mps = vy;
  f.heading_rad = 0.3f;
  f.valid = true;
  return f;
}

TEST(FixFilter, AnIdealFixPassesBitForBit) {
  FixFilter f;
  f.configure(0.0f, 0.05f, 0.02f);
  for (int k = 0; k < 100; ++k) {
    const LocalizationFix in = fix_at(0.1f * k + 0.0123f, -7.77f * k, 1.5f, -0.25f);
    const LocalizationFix out = f.update(in);
    EXPECT_EQ(out.x_m, in.x_m);
    EXPECT_EQ(out.y_m, in.y_m);
    EXPECT_EQ(out.heading_rad, in.heading_rad);
  }
}

// Steady state of predict (p + q) and update (p r / (p + r)): the prior variance solves
// m^2 - q m - q r = 0.
TEST(FixFilter, VarianceConvergesToTheRiccatiSteadyState) {
  const float sigma = 0.3f, sigma_v = 0.05f, dt = 0.02f;
  FixFilter f;
  f.configure(sigma, sigma_v, dt);
  for (int k = 0; k < 5000; ++k) f.update(fix_at(0.0f, 0.0f, 0.0f, 0.0f));
  const double q = std::pow(sigma_v * dt, 2), r = sigma * sigma;
  const double prior = 0.5 * (q + std::sqrt(q * q + 4 * q * r));
  const double posterior = prior * r / (prior + r);
  EXPECT_NEAR(f.variance(), posterior, 1e-3 * posterior);
}

// A flight with noisy fixes: the filtered error is the filter's own standard deviation (a few
// centimetres), not the fix's 0.3 m.
TEST(FixFilter, ANoisyFlightComesOutWithinTheFiltersVariance) {
  for (const float sigma_v : {0.0f, 0.1f}) {
    const float sigma = 0.3f, dt = 0.02f;
    FixFilter f;
    f.configure(sigma, std::max(sigma_v, 0.05f), dt);
    std::mt19937 rng(11);
    std::normal_distribution<float> n(0.0f, 1.0f);
    double x = 0, y = 0, sum_sq = 0, raw_sq = 0;
    int counted = 0;
    for (int k = 0; k < 20000; ++k) {
      // A vehicle turning slowly at 2 m/s.
      const double a = 0.05 * k * dt;
      const double vx = 2.0 * std::cos(a), vy = 2.0 * std::sin(a);
      x += vx * dt;
      y += vy * dt;
      const float ex = sigma * n(rng), ey = sigma * n(rng);
      const LocalizationFix out = f.update(fix_at(
          static_cast<float>(x) + ex, static_cast<float>(y) + ey,
          static_cast<float>(vx) + sigma_v * n(rng), static_cast<float>(vy) + sigma_v * n(rng)));
      if (k < 2000) continue;  // 40 s to settle
      sum_sq += std::pow(out.x_m - x, 2) + std::pow(out.y_m - y, 2);
      raw_sq += ex * ex + ey * ey;
      ++counted;
    }
    const double rms = std::sqrt(sum_sq / counted / 2), raw = std::sqrt(raw_sq / counted / 2);
    EXPECT_NEAR(raw, sigma, 0.01);
    EXPECT_LT(rms, 0.06) << "sigma_v " << sigma_v;  // 0.3 m in, a few cm out
    EXPECT_LT(rms, 3.0 * std::sqrt(f.variance()) + 0.01) << "sigma_v " << sigma_v;
  }
}

TEST(FixFilter, AJumpRestartsAtTheFixAndAnInvalidFixRestarts) {
  FixFilter f;
  f.configure(0.2f, 0.05f, 0.02f);
  for (int k = 0; k < 500; ++k) f.update(fix_at(1.0f, 2.0f, 0.0f, 0.0f));
  EXPECT_NEAR(f.update(fix_at(1.1f, 2.0f, 0.0f, 0.0f)).x_m, 1.0f, 0.01f);  // filtered
  LocalizationFix out = f.update(fix_at(11.0f, 2.0f, 0.0f, 0.0f));         // 10 m off
  EXPECT_EQ(out.x_m, 11.0f);
  EXPECT_EQ(f.resets(), 1u);
  LocalizationFix bad = fix_at(50.0f, 50.0f, 0.0f, 0.0f);
  bad.valid = false;
  out = f.update(bad);
  EXPECT_FALSE(out.valid);
  EXPECT_EQ(out.x_m, 50.0f);
  out = f.update(fix_at(-3.0f, 4.0f, 0.0f, 0.0f));  // first valid fix after: taken as it is
  EXPECT_EQ(out.x_m, -3.0f);
  EXPECT_EQ(out.y_m, 4.0f);
  EXPECT_EQ(f.resets(), 1u);
}

}  // namespace
