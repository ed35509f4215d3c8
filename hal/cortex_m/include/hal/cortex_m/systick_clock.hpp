#pragma once
// The controller's tick clock on a Cortex-M: SysTick counting down from the processor clock,
// one interrupt per controller tick. now() is the number of interrupts since start(), so a
// step that overruns its tick shows up as a skipped tick (the controller counts overruns).
//
// counts() is the finer time base, in processor clock counts since start(): the tick count
// times the reload period plus the progress of the current period. The processor-in-the-loop
// image meters each step with it; under `qemu-system-arm -icount shift=0` the virtual clock
// advances one nanosecond per instruction, so on mps2 boards (25 MHz) one count is 40
// instructions.
#include <cstdint>

#include "hal/clock.hpp"

namespace swarm::hal::cortex_m {

class SysTickClock final : public Clock {
 public:
  // core_hz: the processor clock that drives SysTick (CLKSOURCE = processor).
  SysTickClock(std::uint32_t core_hz, std::uint32_t tick_period_us);
  SysTickClock(const SysTickClock&) = delete;
  SysTickClock& operator=(const SysTickClock&) = delete;

  // False when the period does not fit SysTick's 24-bit reload at this clock.
  bool valid() const { return reload_ != 0; }
  // Programs SysTick and enables its interrupt; from now on the SysTick interrupt advances this
  // clock. There is one SysTick: starting a second clock takes it over from the first.
  bool start();
  void stop();

  Tick now() const override { return ticks_; }
  std::uint32_t tick_period_us() const override { return period_us_; }

  std::uint32_t core_hz() const { return core_hz_; }
  std::uint32_t counts_per_tick() const { return reload_ + 1u; }
  std::uint64_t counts() const;

  // Called by SysTick_Handler (interrupt context) only.
  void on_interrupt() { ticks_ = ticks_ + 1u; }

 private:
  std::uint32_t core_hz_;
  std::uint32_t period_us_;
  std::uint32_t reload_ = 0;
  volatile Tick ticks_ = 0;
};

}  // namespace swarm::hal::cortex_m
