#pragma once
// SIGINT and SIGTERM end a run at the next tick boundary: run_scenario() stops after the tick
// it is in, every output is written whole and metrics.json says "interrupted". Every signal
// within kDuplicateWindowMs of the first is a copy of it, the same request (`timeout` sends
// its child each signal twice, the second copy possibly late; Ctrl-C under `timeout` arrives
// from the terminal and again from timeout). A signal after that window, once the run has
// read the request, ends the process at once, leaving only temporary files (*.partial) and
// no manifest: a second Ctrl-C a moment later still stops a run that is slow to finish.
namespace swarm::sim {

inline constexpr long long kDuplicateWindowMs = 1000;

// Installs the handlers for its lifetime (swarm_sim, all modes) and clears the request.
class InterruptGuard {
 public:
  InterruptGuard();
  ~InterruptGuard();
  InterruptGuard(const InterruptGuard&) = delete;
  InterruptGuard& operator=(const InterruptGuard&) = delete;
};

// True once a signal asked the run to stop (and until clear_interrupt()); from the first true,
// a signal kDuplicateWindowMs or more after the first ends the process.
bool interrupt_requested();
// What the handler does; for tests.
void request_interrupt();
void clear_interrupt();

}  // namespace swarm::sim
