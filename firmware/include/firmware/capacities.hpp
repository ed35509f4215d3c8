#pragma once
// Compile-time capacities of the firmware. SWARM_MAX_AGENTS comes from the CMake cache
// variable of the same name (the one place it is chosen); everything sized by the number
// of agents is sized by kMaxAgents, and every input beyond a capacity is counted, not stored.
#include <cstddef>
#include <cstdint>

#include "can_protocol/identifier.hpp"

#ifndef SWARM_MAX_AGENTS
#error "SWARM_MAX_AGENTS must be defined by the build (CMake cache variable)"
#endif

namespace swarm::fw {

inline constexpr std::size_t kMaxAgents = SWARM_MAX_AGENTS;
static_assert(kMaxAgents >= 2 && kMaxAgents <= can::kMaxNodeId,
              "agent IDs are the 7-bit CAN node IDs 1..127");

inline constexpr std::size_t kMaxWaypoints = 16;         // leader's mission route
inline constexpr std::size_t kMaxObstacles = 8;          // distinct obstacles in one scan
inline constexpr std::size_t kMaxRxFramesPerStep = 256;  // bound on receive work per step

}  // namespace swarm::fw
