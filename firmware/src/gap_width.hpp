#pragma once
// A gap's width (docs/ALGORITHM.md, "Gap width, and Safe_dist"): each side fitted with a few
// straight runs through its returns, the width the shortest distance between the two fits.
// Internal to firmware/src: obstacle detection (Algorithm 2) calls it for each pair of
// obstacles ahead.
#include <cstdint>

#include "beam_geometry.hpp"
#include "firmware/obstacle_detection.hpp"

namespace swarm::fw::beams {

// Beams counter-clockwise from `first`, `count` of them (all with returns): one side of a gap,
// an obstacle's beams (maybe across 359 -> 0).
struct Side {
  std::size_t first = 0;
  std::size_t count = 0;
  std::size_t at(std::size_t k) const { return (first + k) % kBeams; }
  bool holds(std::size_t i) const { return (i + kBeams - first) % kBeams < count; }
};

inline Side side_of(const DetectedObstacle& o) {
  return {o.first_beam, (o.last_beam + kBeams - o.first_beam) % kBeams + 1u};
}

// True when every return of obstacles (lo, hi) of `d` lies beyond the line through the mouth
// edges a and b, seen from the sensor: they are seen through the gap, not in it.
bool behind_mouth(const BeamFrame& s, const Detection& d, std::size_t lo, std::size_t hi, Point a,
                  Point b);

// The gap between obstacle i (right) and obstacle j (left) of `d`, measured on the scan `f`
// (gap_width.cpp says how); false when it cannot be measured.
bool measure_gap(const BeamFrame& f, const Detection& d, std::uint8_t i, std::uint8_t j, Gap& g);

}  // namespace swarm::fw::beams
