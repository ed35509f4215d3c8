#pragma once
// swarm_sim's live modes (docs/HOSTED_NODES.md): the run of run_scenario() with
// SocketCAN attached.
//
//   mirror        --can IFACE: the in-process lockstep, every bus frame also on IFACE, frames
//                 others send on IFACE join the simulated bus
//   hosted-nodes  --can IFACE --hosted: every agent's firmware in its own swarm_node process,
//                 SYNC per tick on IFACE, plant data and steps over the plant interface
#include <string>
#include <vector>

#include "hal/linux/linux_can_port.hpp"
#include "sim_host/lockstep.hpp"
#include "sim_host/run.hpp"

namespace swarm::sim {

struct LiveOptions {
  std::string can;  // the swarm bus interface
  hal::socketcan::Filter filter = hal::socketcan::Filter::All;
  bool hosted = false;
  std::string plant = "vcan1";
  std::string spawn;  // swarm_node to start once per agent; empty: user starts them
  std::vector<std::string> node_args;  // passed to every spawned node
  LockstepOptions lockstep;
};

// Exit codes of the live modes, beyond swarm_sim's own (0 ok, 2 usage, 3 output, 4 internal).
inline constexpr int kExitInterface = 5;  // an interface could not be opened or written,
                                          // or the nodes did not come up
inline constexpr int kExitNode = 6;       // a node fell silent, died or diverged mid-run
inline constexpr int kExitInterrupted = 130;

struct LiveOutcome {
  int status = 0;
  std::string error;
  nlohmann::json metrics;            // of the ticks run (also when the run stopped early)
  std::vector<std::string> removed;  // files of an earlier run removed from the folder
  std::string link_summary;          // the swarm bus interface's one line (GatewayStats)
};

// Output errors throw std::runtime_error, as run_scenario() does. SIGINT/SIGTERM (with the
// caller's InterruptGuard, sim_host/interrupt.hpp) end the run at a tick boundary in both
// modes, as in-process; the outputs are whole and manifest.json is written last.
LiveOutcome run_live(const Scenario& scenario, const SimulationOptions& options,
                     const RecorderOptions& outputs, const TickObserver& observer,
                     const LiveOptions& live);

}  // namespace swarm::sim
