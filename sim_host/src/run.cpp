#include "sim_host/run.hpp"

#include <vector>

#include "sim_host/interrupt.hpp"
#include "sim_host/run_outputs.hpp"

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
  std::string error;
  while (!sim.finished()) {
    delivered.clear();
    sim.prepare_tick();
    if (!hooks.step_controllers(sim)) {
      error = hooks.stop_reason();
      break;
    }
    recorder.sample(sim);
    sim.finish_tick(delivered);
    recorder.frames(delivered);
    if (!hooks.after_tick(sim, delivered)) {
      error = hooks.stop_reason();
      break;
    }
    if (observer && !observer(sim)) break;
    if (interrupt_requested()) break;  // at a tick boundary: every output ends with tick k
  }
  const RunEnd end = sim.finished()          ? RunEnd::Complete
                     : interrupt_requested() ? RunEnd::Interrupted
                                             : RunEnd::Stopped;
  nlohmann::json m = recorder.finish(sim, end, error);
  write_manifest(outputs.out_dir, m["run"], recorder.outputs(), recorder.digests());
  return m;
}

}  // namespace swarm::sim
