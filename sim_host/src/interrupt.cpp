#include "sim_host/interrupt.hpp"

#include <signal.h>

#include <csignal>

namespace swarm::sim {
namespace {

// Process-wide by nature: a signal is delivered to the process, not to a run.
volatile std::sig_atomic_t g_requested = 0;
volatile std::sig_atomic_t g_seen = 0;  // the run has read the request
struct sigaction g_old_int {};
struct sigaction g_old_term {};

extern "C" void on_interrupt(int sig) {
  // A signal after the run saw the first one ends the process at once. Duplicates of the
  // first, before the run read it, are one request: `timeout` forwards a signal to its child
  // and then to its whole process group, so the child gets two within microseconds (a
  // second SIGINT with SA_RESETHAND killed swarm_sim with no outputs: vcan.interrupt).
  if (g_requested != 0 && g_seen != 0) {
    std::signal(sig, SIG_DFL);
    std::raise(sig);
    return;
  }
  g_requested = 1;
}

}  // namespace

InterruptGuard::InterruptGuard() {
  g_requested = 0;
  g_seen = 0;
  struct sigaction sa {};
  sa.sa_handler = on_interrupt;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;
  sigaction(SIGINT, &sa, &g_old_int);
  sigaction(SIGTERM, &sa, &g_old_term);
}

InterruptGuard::~InterruptGuard() {
  sigaction(SIGINT, &g_old_int, nullptr);
  sigaction(SIGTERM, &g_old_term, nullptr);
}

bool interrupt_requested() {
  if (g_requested == 0) return false;
  g_seen = 1;
  return true;
}

void request_interrupt() {
  g_requested = 1;
}

void clear_interrupt() {
  g_requested = 0;
  g_seen = 0;
}

}  // namespace swarm::sim
