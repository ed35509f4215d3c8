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

// A set of agent IDs; index = ID (0 unused).
using AgentSet = std::array<bool, kMaxAgents + 1>;

// Largest distance between corresponding points of a and b over IDs 1..n (only those in
// `counted`, when given); negative when one of them is missing from either shape (then the
// shapes cannot be said to match).
float max_deviation(const Shape& a, const Shape& b, std::uint8_t n,
                    const AgentSet* counted = nullptr);

// Every agent 1..n (every one in `counted`, when given) has a point.
inline bool complete(const Shape& s, std::uint8_t n, const AgentSet* counted = nullptr) {
  for (std::uint8_t i = 0; i < n && i < kMaxAgents; ++i) {
    if (counted != nullptr && !(*counted)[i + 1u]) continue;
    if (!s.known[i]) return false;
  }
  return true;
}

}  // namespace swarm::fw
