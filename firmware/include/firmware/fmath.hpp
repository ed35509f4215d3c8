#pragma once
// The firmware's own float math. libm differs between newlib and glibc in the last bits of
// sin/cos/atan2; these polynomial versions give the same bits on the host and the target
// (with -ffp-contract=off), so a processor-in-the-loop run can match the simulation exactly.
// Accuracy: a few float ulps over the whole range (tests/firmware/fmath_test.cpp).
#include <cstdint>

namespace swarm::fw::fm {

inline constexpr float kPi = 3.14159265358979f;
inline constexpr float kTwoPi = 6.28318530717959f;
inline constexpr float kHalfPi = 1.57079632679490f;
inline constexpr float kDegPerRad = 57.2957795130823f;
inline constexpr float kRadPerDeg = 0.0174532925199433f;

inline float abs(float x) {
  return x < 0.0f ? -x : x;
}
inline float min(float a, float b) {
  return b < a ? b : a;
}
inline float max(float a, float b) {
  return a < b ? b : a;
}
inline float clamp(float x, float lo, float hi) {
  return x < lo ? lo : (x > hi ? hi : x);
}

// IEEE square root: correctly rounded on both x86 (sqrtss) and Cortex-M4F (vsqrt.f32).
inline float sqrt(float x) {
  return x > 0.0f ? __builtin_sqrtf(x) : 0.0f;
}

inline std::int32_t round_to_int(float x) {
  return x >= 0.0f ? static_cast<std::int32_t>(x + 0.5f) : -static_cast<std::int32_t>(-x + 0.5f);
}

// Angle reduced to [-pi, pi]. Cody-Waite split of 2*pi keeps the reduction accurate.
inline float wrap_pi(float a) {
  if (a >= -kPi && a <= kPi) return a;
  if (!(a > -1.0e5f && a < 1.0e5f)) return 0.0f;  // NaN or absurd: a defined answer
  const float k = static_cast<float>(round_to_int(a * (1.0f / kTwoPi)));
  constexpr float kTwoPiHi = 6.28125f;                 // exact in 8 bits
  constexpr float kTwoPiLo = 0.00193530717958647692f;  // 2*pi - kTwoPiHi
  float r = (a - k * kTwoPiHi) - k * kTwoPiLo;
  if (r > kPi) r -= kTwoPi;
  if (r < -kPi) r += kTwoPi;
  return r;
}

namespace detail {
// |r| <= pi/4: Taylor series to the term below float precision.
inline float sin_kernel(float r) {
  const float r2 = r * r;
  return r *
         (1.0f + r2 * (-1.0f / 6 + r2 * (1.0f / 120 + r2 * (-1.0f / 5040 + r2 * (1.0f / 362880)))));
}
inline float cos_kernel(float r) {
  const float r2 = r * r;
  return 1.0f +
         r2 * (-0.5f + r2 * (1.0f / 24 +
                             r2 * (-1.0f / 720 + r2 * (1.0f / 40320 + r2 * (-1.0f / 3628800)))));
}
// sin and cos of a reduced to quadrant q and remainder r.
inline void quadrant(float a, std::int32_t& q, float& r) {
  a = wrap_pi(a);
  q = round_to_int(a * (1.0f / kHalfPi));
  constexpr float kHalfPiHi = 1.5703125f;
  constexpr float kHalfPiLo = 4.83826794897e-4f;
  r = (a - static_cast<float>(q) * kHalfPiHi) - static_cast<float>(q) * kHalfPiLo;
}
}  // namespace detail

inline float sin(float a) {
  std::int32_t q = 0;
  float r = 0.0f;
  detail::quadrant(a, q, r);
  switch (q & 3) {
    case 0:
      return detail::sin_kernel(r);
    case 1:
      return detail::cos_kernel(r);
    case 2:
      return -detail::sin_kernel(r);
    default:
      return -detail::cos_kernel(r);
  }
}

inline float cos(float a) {
  std::int32_t q = 0;
  float r = 0.0f;
  detail::quadrant(a, q, r);
  switch (q & 3) {
    case 0:
      return detail::cos_kernel(r);
    case 1:
      return -detail::sin_kernel(r);
    case 2:
      return -detail::cos_kernel(r);
    default:
      return detail::sin_kernel(r);
  }
}

// atan(x) for 0 <= x <= 1, via atan(x) = pi/4 + atan((x-1)/(x+1)) above tan(pi/8).
inline float atan_unit(float x) {
  constexpr float kTanPi8 = 0.414213562373095f;
  float offset = 0.0f;
  if (x > kTanPi8) {
    x = (x - 1.0f) / (x + 1.0f);
    offset = kPi / 4.0f;
  }
  const float x2 = x * x;
  const float p =
      x *
      (1.0f + x2 * (-1.0f / 3 +
                    x2 * (1.0f / 5 +
                          x2 * (-1.0f / 7 +
                                x2 * (1.0f / 9 +
                                      x2 * (-1.0f / 11 + x2 * (1.0f / 13 + x2 * (-1.0f / 15))))))));
  return offset + p;
}

inline float atan2(float y, float x) {
  const float ax = abs(x);
  const float ay = abs(y);
  if (ax == 0.0f && ay == 0.0f) return 0.0f;
  float a = ay <= ax ? atan_unit(ay / ax) : kHalfPi - atan_unit(ax / ay);
  if (x < 0.0f) a = kPi - a;
  return y < 0.0f ? -a : a;
}

inline float hypot(float x, float y) {
  return sqrt(x * x + y * y);
}

}  // namespace swarm::fw::fm
