#pragma once
// The firmware's own float math. libm differs between newlib and glibc in the last bits of
// sin/cos/atan2; these polynomial versions give the same bits on the host and the target
// (with -ffp-contract=off), so a processor-in-the-loop run can match the simulation exactly.
// Accuracy: a few float ulps over the whole range (tests/firmware/fmath_test.cpp).
#include <bit>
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

constexpr std::int32_t round_to_int(float x) {
  return x >= 0.0f ? static_cast<std::int32_t>(x + 0.5f) : -static_cast<std::int32_t>(-x + 0.5f);
}

// Angle reduced to [-pi, pi]. Cody-Waite split of 2*pi keeps the reduction accurate.
constexpr float wrap_pi(float a) {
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
constexpr float sin_kernel(float r) {
  const float r2 = r * r;
  return r *
         (1.0f + r2 * (-1.0f / 6 + r2 * (1.0f / 120 + r2 * (-1.0f / 5040 + r2 * (1.0f / 362880)))));
}
constexpr float cos_kernel(float r) {
  const float r2 = r * r;
  return 1.0f +
         r2 * (-0.5f + r2 * (1.0f / 24 +
                             r2 * (-1.0f / 720 + r2 * (1.0f / 40320 + r2 * (-1.0f / 3628800)))));
}
// sin and cos of a reduced to quadrant q and remainder r.
constexpr void quadrant(float a, std::int32_t& q, float& r) {
  a = wrap_pi(a);
  q = round_to_int(a * (1.0f / kHalfPi));
  constexpr float kHalfPiHi = 1.5703125f;
  constexpr float kHalfPiLo = 4.83826794897e-4f;
  r = (a - static_cast<float>(q) * kHalfPiHi) - static_cast<float>(q) * kHalfPiLo;
}
}  // namespace detail

constexpr float sin(float a) {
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

constexpr float cos(float a) {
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

// cos(a) and sin(a) from one reduction: the same bits as the two calls, for the many beams and
// directions that need both.
struct CosSin {
  float cos = 0.0f;
  float sin = 0.0f;
};
constexpr CosSin cos_sin(float a) {
  std::int32_t q = 0;
  float r = 0.0f;
  detail::quadrant(a, q, r);
  const float c = detail::cos_kernel(r);
  const float s = detail::sin_kernel(r);
  switch (q & 3) {
    case 0:
      return {c, s};
    case 1:
      return {-s, c};
    case 2:
      return {-c, -s};
    default:
      return {s, -c};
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

inline constexpr float kLn2 = 0.693147180559945f;

namespace detail {
// 2^k as a float for -126 <= k <= 127, built from its bits.
inline float pow2(std::int32_t k) {
  return std::bit_cast<float>(static_cast<std::uint32_t>(k + 127) << 23);
}
// ln 2 split for the reductions: kLn2Hi has 8 significant bits, so k * kLn2Hi is exact.
inline constexpr float kLn2Hi = 0.69140625f;
inline constexpr float kLn2Lo = 1.74093055995e-3f;  // ln 2 - kLn2Hi, rounded to float
}  // namespace detail

// e^x. x = k ln2 + r with |r| <= ln2/2 (Cody-Waite), e^r by its Taylor series to r^7/7!
// (the next term is below 6e-9 relative), then the exponent added in two exact factors so
// that subnormal results and 2^128 * (r < 0) stay representable. NaN gives NaN, overflow
// +inf, underflow 0.
inline float exp(float x) {
  if (x != x) return x;
  if (x > 88.7228317f) return __builtin_inff();
  if (x < -103.972084f) return 0.0f;
  const std::int32_t k = round_to_int(x * 1.44269504088896f);
  const float kf = static_cast<float>(k);
  const float r = (x - kf * detail::kLn2Hi) - kf * detail::kLn2Lo;
  const float p =
      1.0f +
      r * (1.0f + r * (0.5f + r * (1.0f / 6 +
                                   r * (1.0f / 24 +
                                        r * (1.0f / 120 + r * (1.0f / 720 + r * (1.0f / 5040)))))));
  const std::int32_t k1 = k / 2;
  return p * detail::pow2(k1) * detail::pow2(k - k1);
}

// Natural logarithm. x = 2^e m with sqrt(1/2) <= m < sqrt(2); ln m = 2 atanh(s) with
// s = (m-1)/(m+1), |s| <= 0.1716, by its series to s^9 (next term below 1e-9). Subnormal x is
// scaled up first. x < 0 or NaN gives NaN, 0 gives -inf, +inf gives +inf.
inline float log(float x) {
  if (!(x >= 0.0f)) return __builtin_nanf("");
  if (x == 0.0f) return -__builtin_inff();
  if (x > 3.40282347e38f) return x;
  std::int32_t e = 0;
  if (x < 1.17549435e-38f) {
    x *= 8388608.0f;  // 2^23
    e = -23;
  }
  const std::uint32_t bits = std::bit_cast<std::uint32_t>(x);
  e += static_cast<std::int32_t>(bits >> 23) - 127;
  float m = std::bit_cast<float>((bits & 0x007FFFFFu) | 0x3F800000u);  // [1, 2)
  if (m > 1.41421356f) {
    m *= 0.5f;
    ++e;
  }
  const float s = (m - 1.0f) / (m + 1.0f);
  const float s2 = s * s;
  const float lm =
      2.0f * s * (1.0f + s2 * (1.0f / 3 + s2 * (1.0f / 5 + s2 * (1.0f / 7 + s2 * (1.0f / 9)))));
  const float ef = static_cast<float>(e);
  return ef * detail::kLn2Hi + (lm + ef * detail::kLn2Lo);
}

}  // namespace swarm::fw::fm
