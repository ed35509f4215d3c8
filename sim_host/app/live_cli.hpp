#pragma once
// swarm_sim's options of the live modes (--can, --hosted, ...) and their run, kept here so
// that swarm_sim.cpp only wires them in.
#include <CLI/CLI.hpp>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "cli_flags.hpp"
#include "sim_flags.hpp"
#include "sim_host/hosted_node.hpp"
#include "sim_host/live_run.hpp"

namespace swarm::sim {

// --realtime: a tick takes step_ms / FACTOR of wall time; below 0.001 one 20 ms tick takes
// over 20 s (a 120 s flight, 33 hours), above 1e6 the pacing means nothing.
inline constexpr double kMinRealtime = 0.001;
inline constexpr double kMaxRealtime = 1e6;

struct LiveCli {
  std::string can, plant = "vcan1", spawn, filter = "all";
  bool hosted = false, allow_node_loss = false;
  int node_timeout_ms = 2000, start_timeout_ms = 10000;
  double realtime = 0.0;

  bool active() const { return !can.empty(); }
};

inline void add_live_options(CLI::App& app, LiveCli& c) {
  const char* group = "Live (SocketCAN; docs/HOSTED_NODES.md)";
  auto* can = app.add_option("--can", c.can,
                             "swarm bus interface: every frame of the simulated bus is also "
                             "written there, frames others send there join the bus")
                  ->check(interface_name())
                  ->group(group);
  auto* hosted = app.add_flag("--hosted", c.hosted,
                              "hosted-nodes mode: every agent's firmware runs in its own "
                              "swarm_node process, kept in lockstep by SYNC frames on --can")
                     ->needs(can)
                     ->group(group);
  app.add_option("--plant", c.plant, "plant link interface of --hosted (CAN FD, MTU 72)")
      ->check(interface_name())
      ->needs(hosted)
      ->capture_default_str()
      ->group(group);
  app.add_option("--spawn", c.spawn,
                 "start this swarm_node once per agent (without it, start them yourself: "
                 "swarm_node --scenario FILE --id N)")
      ->check(cli::non_empty())
      ->needs(hosted)
      ->group(group);
  app.add_option("--node-timeout-ms", c.node_timeout_ms,
                 "a node that has not answered a tick after this long stops the run (or is "
                 "dropped with --allow-node-loss)")
      ->check(CLI::Range(1, 3600000))
      ->needs(hosted)
      ->capture_default_str()
      ->group(group);
  app.add_option("--start-timeout-ms", c.start_timeout_ms, "wait this long for every node's Hello")
      ->check(CLI::Range(1, 3600000))
      ->needs(hosted)
      ->capture_default_str()
      ->group(group);
  app.add_flag("--allow-node-loss", c.allow_node_loss,
               "keep flying when a node dies or falls silent: its vehicle hovers, the others "
               "see it go offline after the heartbeat timeout")
      ->needs(hosted)
      ->group(group);
  app.add_option("--realtime", c.realtime,
                 "pace the run at FACTOR x real time (1 = live; 0.001 to 1e6; default: as fast "
                 "as possible)")
      ->check(cli::number_in(kMinRealtime, kMaxRealtime))
      ->needs(can)
      ->group(group);
  app.add_option("--can-filter", c.filter,
                 "frames taken in from --can: all (every data frame, as on a real bus) or swarm "
                 "(the swarm's identifier space only)")
      ->check(CLI::IsMember({"all", "swarm"}))
      ->needs(can)
      ->capture_default_str()
      ->group(group);
}

// Runs the live mode the options ask for; throws ScenarioError when the scenario's faults
// cannot be flown in hosted-nodes mode.
inline LiveOutcome run_live_cli(const LiveCli& c, const Scenario& scenario,
                                const std::string& scenario_path, const SimulationOptions& options,
                                const RecorderOptions& outputs, const TickObserver& observer) {
  LiveOptions live;
  live.can = c.can;
  live.filter = c.filter == "swarm" ? hal::socketcan::Filter::Swarm : hal::socketcan::Filter::All;
  live.hosted = c.hosted;
  live.plant = c.plant;
  live.spawn = c.spawn;
  live.lockstep.node_timeout_ms = c.node_timeout_ms;
  live.lockstep.start_timeout_ms = c.start_timeout_ms;
  live.lockstep.allow_node_loss = c.allow_node_loss;
  live.lockstep.realtime = c.realtime;
  if (c.hosted) {
    if (const std::string problem = hosted_mode_problem(scenario.faults, scenario_path);
        !problem.empty()) {
      throw ScenarioError(problem);
    }
    const std::string algorithm = to_string(scenario.algorithm);
    // A node waits for its next tick longer than the simulator waits for the slowest node.
    const double paced_ms =
        c.realtime > 0 ? 3.0 * static_cast<double>(scenario.step_ms) / c.realtime : 0.0;
    const int node_wait = static_cast<int>(2.0 * c.node_timeout_ms + paced_ms) + 5000;
    live.node_args = {"--scenario",
                      std::filesystem::absolute(scenario_path).string(),
                      "--can",
                      c.can,
                      "--plant",
                      c.plant,
                      "--algorithm",
                      algorithm,
                      "--timeout-ms",
                      std::to_string(node_wait),
                      "--start-timeout-ms",
                      std::to_string(c.start_timeout_ms + 5000)};
    // The node reads the scenario's key itself; naming the file says which key it flies
    // (node_N.log shows the command, never the key).
    if (scenario.has_swarm_key) {
      std::filesystem::path key(scenario.key_file);
      if (key.is_relative()) key = std::filesystem::path(scenario_path).parent_path() / key;
      live.node_args.push_back("--key-file");
      live.node_args.push_back(std::filesystem::absolute(key).string());
    }
  }
  return run_live(scenario, options, outputs, observer, live);
}

}  // namespace swarm::sim
