#include "sim_host/interrupt.hpp"

#include <signal.h>
#include <time.h>

#include <csignal>

namespace swarm::sim {
namespace {

// Process-wide by nature: a signal is delivered to the process, not to a run.
volatile std::sig_atomic_t g_requested = 0;
volatile std::sig_atomic_t g_seen = 0;  // the run has read the request
// When the first signal came, in ms of CLOCK_MONOTONIC (clock_gettime is async-signal-safe).
// sig_atomic_t is what a handler may write, so seconds and milliseconds are kept apart.
volatile std::sig_atomic_t g_first_s = 0;
volatile std::sig_atomic_t g_first_ms = 0;
struct sigaction g_old_int {};
struct sigaction g_old_term {};

long long monotonic_ms() {
  timespec t{};
  clock_gettime(CLOCK_MONOTONIC, &t);
  return static_cast<long long>(t.tv_sec) * 1000 + t.tv_nsec / 1000000;
}

void record_request(long long now) {
  g_first_s = static_cast<std::sig_atomic_t>(now / 1000);
  g_first_ms = static_cast<std::sig_atomic_t>(now % 1000);
  g_requested = 1;
}

extern "C" void on_interrupt(int sig) {
  // Copies of the first signal are the same request: `timeout` forwards a signal to its child
  // and then to its whole process group, and Ctrl-C under `timeout` reaches swarm_sim from
  // the terminal and again from timeout. The copies can come after the run has read the
  // first and begun writing its outputs (on a loaded machine timeout's second kill() can be
  // many ms late: the clean-clone CI's vcan.interrupt lost live.json and the manifest so), so
  // a copy is any signal within kDuplicateWindowMs of the first, seen or not. Only a signal
  // after that, once the run has read the request, ends the process at once.
  const long long now = monotonic_ms();
  if (g_requested != 0) {
    const long long first = static_cast<long long>(g_first_s) * 1000 + g_first_ms;
    if (g_seen != 0 && now - first >= kDuplicateWindowMs) {
      std::signal(sig, SIG_DFL);
      std::raise(sig);
    }
    return;
  }
  record_request(now);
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
  if (g_requested == 0) record_request(monotonic_ms());
}

void clear_interrupt() {
  g_requested = 0;
  g_seen = 0;
}

}  // namespace swarm::sim
