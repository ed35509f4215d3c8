#pragma once
// Reading the scenario's [[fault]] entries (scenarios/README.md, "Faults"): a part of
// parse_scenario() (scenario.cpp) kept in a file of its own.
#include <toml++/toml.h>
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "sim_host/fault.hpp"

namespace swarm::sim {

struct FaultReadContext {
  // Throws the scenario's error for key at line (scenario.cpp's Reporter::fail).
  std::function<void(std::uint32_t line, const std::string& key, const std::string& what)> fail;
  // " (got VALUE)" as scenario.cpp writes it.
  std::function<std::string(const toml::node&)> got;
  std::uint32_t agents = 0;
  double max_time_s = 0.0;
};

// Every key a [[fault]] entry may have (the schema's row); each kind takes a subset.
const std::vector<std::string_view>& fault_keys();

// The entries of the [[fault]] array (already checked to be an array of tables whose keys
// are among fault_keys()), validated; `fail` is called for the first problem.
std::vector<Fault> read_faults(const toml::array& entries, const FaultReadContext& ctx);

}  // namespace swarm::sim
