#pragma once
// A whole run, start to end, with its outputs: what swarm_sim does, callable from tests.
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "sim_host/run_recorder.hpp"
#include "sim_host/scenario.hpp"
#include "sim_host/simulation.hpp"

namespace swarm::sim {

// Called after each tick; return false to stop the run early (the outputs cover the ticks
// run, metrics.json and manifest.json say "stopped").
using TickObserver = std::function<bool(const Simulation&)>;

// Runs every tick of the scenario, or until an observer or hook stops it or a signal asks
// (sim_host/interrupt.hpp; then the run ends after the tick it is in). Writes the recorder's
// outputs and manifest.json (sim_host/run_outputs.hpp) and returns the metrics.
nlohmann::json run_scenario(const Scenario& scenario, const SimulationOptions& options,
                            const RecorderOptions& outputs, const TickObserver& observer = {});

// Work plugged into every tick of a run: mirroring the bus to a SocketCAN interface, stepping
// the controllers in other processes (sim_host/lockstep.hpp). Returning false stops the run
// like an observer does (the outputs so far are kept); the hook says why.
class TickHooks {
 public:
  virtual ~TickHooks() = default;
  // In place of Simulation::step_controllers(), between prepare_tick() and the recorder.
  virtual bool step_controllers(Simulation& sim) {
    sim.step_controllers();
    return true;
  }
  // After finish_tick(), with the frames the bus completed in the tick (already logged).
  virtual bool after_tick(Simulation& sim, const std::vector<DeliveredFrame>& delivered) {
    (void)sim;
    (void)delivered;
    return true;
  }
  // Why a hook stopped the run (metrics.json "run"."error").
  virtual std::string stop_reason() const { return {}; }
};

nlohmann::json run_scenario(const Scenario& scenario, const SimulationOptions& options,
                            const RecorderOptions& outputs, const TickObserver& observer,
                            TickHooks& hooks);

}  // namespace swarm::sim
