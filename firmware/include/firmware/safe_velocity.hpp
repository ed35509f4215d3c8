#pragma once
// The safety layer's last word on a velocity (docs/ALGORITHM.md, "Collision avoidance").
//
// Everything the agent must respect is a half-plane in velocity space, u . n <= b: towards
// each obstacle sector and each neighbour, no faster than it could still stop short of it
// (closing_speed_limit()). The velocity flown is the one closest to the preferred velocity
// that lies in every half-plane and in the speed disc |u| <= max_speed: one 2-D linear
// program over all of them at once, so no correction can undo another (applied one after
// the other, a neighbour's correction after avoidance turned a velocity back into a wall,
// and removing the part towards an oblique wall return turned it into a neighbour).
//
// Solver: the incremental 2-D linear program of ORCA (van den Berg, Guy, Lin, Manocha,
// "Reciprocal n-body collision avoidance", 2011; RVO2's linearProgram1..3), in a fixed
// order: hard constraints (obstacles) first, then soft ones (neighbours). When no velocity
// satisfies them all, the hard ones still hold (they always admit standing still) and the
// largest violation of the soft ones is made as small as possible.
#include <array>
#include <cstddef>
#include <cstdint>

#include "firmware/agent_config.hpp"
#include "firmware/capacities.hpp"
#include "hal/range_sensor.hpp"

namespace swarm::fw {

// u . normal <= bound, |normal| = 1.
struct HalfPlane {
  Point normal;
  float bound = 0.0f;
};

// The obstacle returns become one constraint every this many beams, which with its neighbour
// implies the constraint of each beam between them (avoidance.cpp): a full scan is at most
// kObstacleSectors constraints.
inline constexpr std::size_t kBeamsPerSector = 5;
inline constexpr std::size_t kObstacleSectors = hal::kRangeBeams / kBeamsPerSector;
static_assert(hal::kRangeBeams % kBeamsPerSector == 0, "sectors must tile the scan");

// The fastest closing speed from which a vehicle that reacts after `reaction_s` and then
// brakes with `brake` still stops within `room`: c * reaction + c^2 / (2 brake) = room.
// Zero for no room.
float closing_speed_limit(float room, float brake, float reaction_s);

class VelocityConstraints {
 public:
  static constexpr std::size_t kMaxHard = kObstacleSectors;
  static constexpr std::size_t kMaxSoft = kMaxAgents;

  // False (and counted) when full; the set stays usable.
  bool add_hard(Point normal, float bound);
  bool add_soft(Point normal, float bound);

  struct Result {
    Point velocity;
    bool feasible = true;         // every constraint holds (to rounding)
    float soft_violation = 0.0f;  // largest u . n - b over the soft constraints, >= 0
  };
  // The velocity closest to `preferred` within |u| <= max_speed and every constraint; if none
  // exists, within the hard ones with the soft ones' largest violation minimal.
  Result solve(Point preferred, float max_speed) const;

  std::size_t hard_count() const { return n_hard_; }
  std::size_t soft_count() const { return n_soft_; }
  std::uint32_t dropped() const { return dropped_; }
  const HalfPlane& hard(std::size_t i) const { return c_[i]; }
  const HalfPlane& soft(std::size_t i) const { return c_[n_hard_ + i]; }

 private:
  std::array<HalfPlane, kMaxHard + kMaxSoft> c_{};  // the hard ones first, then the soft ones
  std::size_t n_hard_ = 0;
  std::size_t n_soft_ = 0;
  std::uint32_t dropped_ = 0;
};

}  // namespace swarm::fw
