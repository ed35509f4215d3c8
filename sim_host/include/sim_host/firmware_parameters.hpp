#pragma once
// The [firmware] table of a scenario file: the agent controller's tuning, every fw::AgentConfig
// field that no other table gives (scenarios/README.md lists them; a test checks that list
// against this one). Defaults are AgentConfig's own (firmware/agent_config.hpp), the rate
// periods at the 20 ms step they are stated for (fw::kDefaultStepMs), kept in time at another.
#include <span>
#include <string_view>

#include "sim_host/scenario.hpp"

namespace swarm::sim {

struct FirmwareParameter {
  std::string_view key;  // in [firmware]
  bool integer;          // else a real number
  double lo;             // lower bound (lo_inclusive) and upper bound (inclusive)
  bool lo_inclusive;
  double hi;
  double (*get)(const Scenario&);
  void (*set)(Scenario&, double);
};

std::span<const FirmwareParameter> firmware_parameters();

}  // namespace swarm::sim
