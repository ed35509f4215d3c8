#pragma once
// SIGINT and SIGTERM end a run at the next tick boundary: run_scenario() stops after the tick
// it is in, every output is written whole and metrics.json says "interrupted". A second
// signal ends the process at once (the handler is installed with SA_RESETHAND), leaving only
// temporary files (*.partial) and no manifest.
namespace swarm::sim {

// Installs the handlers for its lifetime (swarm_sim, all modes) and clears the request.
class InterruptGuard {
 public:
  InterruptGuard();
  ~InterruptGuard();
  InterruptGuard(const InterruptGuard&) = delete;
  InterruptGuard& operator=(const InterruptGuard&) = delete;
};

// True once a signal asked the run to stop (and until clear_interrupt()).
bool interrupt_requested();
// What the handler does; for tests.
void request_interrupt();
void clear_interrupt();

}  // namespace swarm::sim
