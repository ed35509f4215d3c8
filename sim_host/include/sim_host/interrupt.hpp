#pragma once
// SIGINT and SIGTERM end a run at the next tick boundary: run_scenario() stops after the tick
// it is in, every output is written whole and metrics.json says "interrupted". A signal that
// comes after the run has read the first ends the process at once, leaving only temporary
// files (*.partial) and no manifest; copies of the first that come before (`timeout` sends
// its child each signal twice) are the same request.
namespace swarm::sim {

// Installs the handlers for its lifetime (swarm_sim, all modes) and clears the request.
class InterruptGuard {
 public:
  InterruptGuard();
  ~InterruptGuard();
  InterruptGuard(const InterruptGuard&) = delete;
  InterruptGuard& operator=(const InterruptGuard&) = delete;
};

// True once a signal asked the run to stop (and until clear_interrupt()); from the first true,
// the next signal ends the process.
bool interrupt_requested();
// What the handler does; for tests.
void request_interrupt();
void clear_interrupt();

}  // namespace swarm::sim
