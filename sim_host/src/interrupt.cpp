#include "sim_host/interrupt.hpp"

#include <signal.h>

#include <csignal>

namespace swarm::sim {
namespace {

// Process-wide by nature: a signal is delivered to the process, not to a run.
volatile std::sig_atomic_t g_requested = 0;
struct sigaction g_old_int {};
struct sigaction g_old_term {};

extern "C" void on_interrupt(int) {
  g_requested = 1;
}

}  // namespace

InterruptGuard::InterruptGuard() {
  g_requested = 0;
  struct sigaction sa {};
  sa.sa_handler = on_interrupt;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESETHAND;  // the second signal has its default effect
  sigaction(SIGINT, &sa, &g_old_int);
  sigaction(SIGTERM, &sa, &g_old_term);
}

InterruptGuard::~InterruptGuard() {
  sigaction(SIGINT, &g_old_int, nullptr);
  sigaction(SIGTERM, &g_old_term, nullptr);
}

bool interrupt_requested() {
  return g_requested != 0;
}

void request_interrupt() {
  g_requested = 1;
}

void clear_interrupt() {
  g_requested = 0;
}

}  // namespace swarm::sim
