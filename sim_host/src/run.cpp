#include "sim_host/run.hpp"

#include <vector>

namespace swarm::sim {

nlohmann::json run_scenario(const Scenario& scenario, const SimulationOptions& options,
                            const RecorderOptions& outputs, const TickObserver& observer) {
  Simulation sim(scenario, options);
  RunRecorder recorder(sim, outputs);
  std::vector<DeliveredFrame> delivered;
  while (!sim.finished()) {
    delivered.clear();
    sim.prepare_tick();
    sim.step_controllers();
    recorder.sample(sim);
    sim.finish_tick(delivered);
    recorder.frames(delivered);
    if (observer && !observer(sim)) break;
  }
  return recorder.finish(sim);
}

}  // namespace swarm::sim
