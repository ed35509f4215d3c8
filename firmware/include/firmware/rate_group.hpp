#pragma once
// Rate decimation from the one tick counter: a task with period P runs on the ticks where
// (tick + phase) % P == 0. Agents use their ID as phase so their broadcasts spread over
// the ticks of a period instead of colliding on the bus in one tick.
#include <cstdint>

#include "hal/clock.hpp"

namespace swarm::fw {

constexpr bool rate_due(hal::Tick tick, std::uint16_t period, std::uint16_t phase) {
  return period != 0 && (tick + phase) % period == 0;
}

// Tracks the ticks the scheduler was stepped on: a tick skipped is an overrun (the step
// before it took too long, or the caller fell behind), a tick repeated is refused.
class StepClock {
 public:
  enum class Verdict : std::uint8_t { First, OnTime, Overrun, Repeated };

  constexpr Verdict advance(hal::Tick now) {
    if (!started_) {
      started_ = true;
      last_ = now;
      return Verdict::First;
    }
    if (now == last_) return Verdict::Repeated;
    const hal::Tick missed = now - last_ - 1u;
    last_ = now;
    if (missed == 0) return Verdict::OnTime;
    overruns_ += missed;
    return Verdict::Overrun;
  }
  constexpr std::uint32_t overruns() const { return overruns_; }
  constexpr hal::Tick last() const { return last_; }

 private:
  bool started_ = false;
  hal::Tick last_ = 0;
  std::uint32_t overruns_ = 0;
};

}  // namespace swarm::fw
