#pragma once
// A whole run, start to end, with its outputs: what swarm_sim does, callable from tests.
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>

#include "sim_host/run_recorder.hpp"
#include "sim_host/scenario.hpp"
#include "sim_host/simulation.hpp"

namespace swarm::sim {

// Called after each tick; return false to stop the run early (the outputs written so far are
// kept and the metrics cover the ticks run).
using TickObserver = std::function<bool(const Simulation&)>;

nlohmann::json run_scenario(const Scenario& scenario, const SimulationOptions& options,
                            const RecorderOptions& outputs, const TickObserver& observer = {});

}  // namespace swarm::sim
