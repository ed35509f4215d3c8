#pragma once
// A double in fixed notation with `precision` digits after the point, the same characters as
// std::to_chars(first, last, v, std::chars_format::fixed, precision) (and printf("%.*f") in
// the C locale), in a fraction of its time for the values a trace holds. The trace's rows are
// a tenth of a 64-agent run's instructions, most of them in to_chars.
//
// How it stays exact: for |v| 10^precision below 2^52 it rounds y = v 10^precision (one
// rounding, at most half an ulp of y from the exact product) to an integer and prints its
// digits; that integer is the correctly rounded exact product unless y lies within a few ulps
// of a half, and those cases (and every other: large values, infinities, NaN, precision above
// 9) go to std::to_chars.
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>

namespace swarm::sim {

// Writes into [first, last) and returns the end; the range must hold the result (352 bytes
// hold any double at precision 9 and below, as for std::to_chars).
inline char* format_fixed(char* first, char* last, double v, int precision) {
  static constexpr double kPow10[] = {1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9};
  const auto exact = [&] {
    return std::to_chars(first, last, v, std::chars_format::fixed, precision).ptr;
  };
  if (precision < 0 || precision > 9 || !std::isfinite(v)) return exact();
  const double y = std::fabs(v) * kPow10[precision];       // 10^p is exact: one rounding
  if (!(y < 4503599627370496.0)) return exact();           // 2^52: y's ulp is below 1
  const auto truncated = static_cast<std::uint64_t>(y);    // y >= 0: floor(y), exactly
  const double frac = y - static_cast<double>(truncated);  // exact (Sterbenz)
  // The exact product is within half an ulp of y (an ulp is at most y 2^-52); a frac more
  // than four ulps from 0.5 rounds the same.
  const double margin = y * 0x1p-50 + 0x1p-1074;
  if (std::fabs(frac - 0.5) <= margin) return exact();
  std::uint64_t n = truncated + (frac > 0.5 ? 1u : 0u);
  // The characters from the right, into a buffer laid out as the result (then one copy):
  // `precision` digits, the point, at least one digit before it, the sign; digits two at a
  // time where they can be.
  static constexpr char kPairs[] =
      "00010203040506070809101112131415161718192021222324252627282930313233343536373839"
      "40414243444546474849505152535455565758596061626364656667686970717273747576777879"
      "8081828384858687888990919293949596979899";
  char text[32];  // y < 2^52: 16 integer digits at most, 9 decimals, point and sign
  char* const end = text + sizeof text;
  char* p = end;
  const auto pair = [&p](std::uint64_t two_digits) {
    p -= 2;
    std::memcpy(p, kPairs + 2u * two_digits, 2);
  };
  if ((precision & 1) != 0) {
    *--p = static_cast<char>('0' + n % 10u);
    n /= 10u;
  }
  for (int k = precision / 2; k > 0; --k) {
    pair(n % 100u);
    n /= 100u;
  }
  if (precision > 0) *--p = '.';
  while (n >= 100u) {
    pair(n % 100u);
    n /= 100u;
  }
  if (n >= 10u) {
    pair(n);
  } else {
    *--p = static_cast<char>('0' + n);
  }
  if (std::signbit(v)) *--p = '-';
  const auto length = static_cast<std::size_t>(end - p);
  std::memcpy(first, p, length);
  return first + length;
}

}  // namespace swarm::sim
