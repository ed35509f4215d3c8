#pragma once
// The scan's beams as geometry (body frame), shared by obstacle detection and the gap-width
// measurement (gap_width.cpp): internal to firmware/src.
#include <array>
#include <cstddef>

#include "firmware/agent_config.hpp"
#include "firmware/fmath.hpp"
#include "hal/range_sensor.hpp"

namespace swarm::fw::beams {

constexpr std::size_t kBeams = hal::kRangeBeams;

constexpr float beam_bearing(std::size_t i) {
  return (hal::kFirstBeamDeg + static_cast<float>(i) * hal::kBeamStepDeg) * fm::kRadPerDeg;
}

inline Point beam_point(const hal::RangeScan& scan, std::size_t i) {
  const float b = beam_bearing(i);
  const fm::CosSin u = fm::cos_sin(b);
  return {scan.range_m[i] * u.cos, scan.range_m[i] * u.sin};
}

// The first beam from `from` on whose return is nearer than `limit` (a beam without a return
// reads max range, as does NaN: never nearer), kBeams if there is none. Most steps see open
// air and three stages ask, so the test runs eight beams at a time without a branch per beam
// (a loop the host compiler vectorises; on the target 7 instructions a beam instead of 11).
// For the first return only: after it, a plain loop over the beams (a call per return made the
// M4F's steps with many returns up to 30 000 instructions heavier).
inline std::size_t first_return(const hal::RangeScan& scan, std::size_t from, float limit) {
  constexpr std::size_t kBlock = 8;
  std::size_t i = from;
  for (; i + kBlock <= kBeams; i += kBlock) {
    unsigned any = 0;
    for (std::size_t k = 0; k < kBlock; ++k) {
      any |= static_cast<unsigned>(scan.range_m[i + k] < limit);
    }
    if (any != 0) break;
  }
  for (; i < kBeams; ++i) {
    if (scan.range_m[i] < limit) return i;
  }
  return kBeams;
}

inline float cross(Point a, Point b) {
  return a.x * b.y - a.y * b.x;
}

inline float dot(Point a, Point b) {
  return a.x * b.x + a.y * b.y;
}

inline Point minus(Point a, Point b) {
  return {a.x - b.x, a.y - b.y};
}

// Every beam's unit direction, body frame: a rotation by one beam step from the previous one,
// seeded with exact trigonometry every 30 beams, so rounding never builds up over more. The
// same for every scan, so made once, at compile time (fm::cos and fm::sin are float
// arithmetic only, which the compiler folds to the bits the target computes; 2.9 KB of
// constants instead of as much stack and 360 rotations per detection).
constexpr std::array<Point, kBeams> make_beam_units() {
  std::array<Point, kBeams> u{};
  const float step = hal::kBeamStepDeg * fm::kRadPerDeg;
  const float cs = fm::cos(step), ss = fm::sin(step);
  for (std::size_t i = 0; i < kBeams; ++i) {
    if (i % 30 == 0) {
      const float b = beam_bearing(i);
      u[i] = {fm::cos(b), fm::sin(b)};
    } else {
      const Point p = u[i - 1];
      u[i] = {p.x * cs - p.y * ss, p.x * ss + p.y * cs};
    }
  }
  return u;
}

inline constexpr std::array<Point, kBeams> kBeamUnits = make_beam_units();

// A scan with its beams' unit directions (kBeamUnits).
struct BeamFrame {
  const hal::RangeScan& scan;
  const std::array<Point, kBeams>& u = kBeamUnits;

  explicit BeamFrame(const hal::RangeScan& s) : scan(s) {}
  Point point(std::size_t beam) const {
    return {scan.range_m[beam] * u[beam].x, scan.range_m[beam] * u[beam].y};
  }
};

}  // namespace swarm::fw::beams
