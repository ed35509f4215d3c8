#pragma once
// From a scenario to each agent's firmware configuration: the one place where scenario
// parameters become firmware parameters (units, rates in ticks, capacities checked).
#include <cstddef>

#include "firmware/agent_config.hpp"
#include "sim_host/scenario.hpp"

namespace swarm::sim {

// Throws ScenarioError when the scenario exceeds a firmware capacity (agents, waypoints).
fw::AgentConfig agent_config(const Scenario& s, std::size_t index);

// Ticks in a period of `ms` milliseconds at the scenario's step, at least 1.
std::uint16_t ticks_for_ms(const Scenario& s, std::uint32_t ms);

}  // namespace swarm::sim
