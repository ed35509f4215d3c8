#include "sim_host/run.hpp"

#include <vector>

namespace swarm::sim {

nlohmann::json run_scenario(const Scenario& scenario, const SimulationOptions& options,
                            const RecorderOptions& outputs, const TickObserver& observer) {
  TickHooks in_process;
  return run_scenario(scenario, options, outputs, observer, in_process);
}

nlohmann::json run_scenario(const Scenario& scenario, const SimulationOptions& options,
                            const RecorderOptions& outputs, const TickObserver& observer,
                            TickHooks& hooks) {
  Simulation sim(scenario, options);
  RunRecorder recorder(sim, outputs);
  std::vector<DeliveredFrame> delivered;
  while (!sim.finished()) {
    delivered.clear();
    sim.prepare_tick();
    if (!hooks.step_controllers(sim)) break;
    recorder.sample(sim);
    sim.finish_tick(delivered);
    recorder.frames(delivered);
    if (!hooks.after_tick(sim, delivered)) break;
    if (observer && !observer(sim)) break;
  }
  return recorder.finish(sim);
}

}  // namespace swarm::sim
