#pragma once
// Flag checks of the simulator's programs that rest on the scenario's own rules (the general
// ones are in tools/cli_flags.hpp).
#include <CLI/CLI.hpp>
#include <string>

#include "cli_flags.hpp"
#include "sim_host/scenario.hpp"

namespace swarm::sim {

// A SocketCAN interface name, by the rule of the scenario's [bus] interface.
inline CLI::Validator interface_name() {
  return CLI::Validator(
      [](std::string& value) -> std::string {
        const std::string problem = interface_name_problem(value);
        return problem.empty() ? problem : problem + " (got " + text::quoted(value) + ")";
      },
      "IFACE");
}

}  // namespace swarm::sim
