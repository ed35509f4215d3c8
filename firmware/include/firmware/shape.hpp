#pragma once
// A formation shape as the paper's point sets: one 2-D point per agent (column = agent ID - 1)
// and which of them are known. TShape (target) and CShape (current) are both of this type.
#include <Eigen/Core>
#include <array>
#include <cstdint>

#include "firmware/capacities.hpp"

namespace swarm::fw {

using ShapePoints = Eigen::Matrix<float, 2, static_cast<int>(kMaxAgents)>;

struct Shape {
  ShapePoints points = ShapePoints::Zero();
  std::array<bool, kMaxAgents> known{};

  void set(std::uint8_t id, float x, float y) {
    points(0, id - 1) = x;
    points(1, id - 1) = y;
    known[id - 1u] = true;
  }
  void clear() { known.fill(false); }
};

// Largest distance between corresponding points of a and b over IDs 1..n; negative when
// some agent is missing from either shape (then the shapes cannot be said to match).
float max_deviation(const Shape& a, const Shape& b, std::uint8_t n);

// Every agent 1..n has a point.
inline bool complete(const Shape& s, std::uint8_t n) {
  for (std::uint8_t i = 0; i < n && i < kMaxAgents; ++i) {
    if (!s.known[i]) return false;
  }
  return true;
}

}  // namespace swarm::fw
