#include "hal/cortex_m/systick_clock.hpp"

#include "hal/cortex_m/registers.hpp"

namespace swarm::hal::cortex_m {
namespace {

// The one piece of file-scope mutable state of the backend: an interrupt handler has no
// arguments, so SysTick_Handler finds the clock it advances here. Written only by start() and
// stop() (with the SysTick interrupt off), read only by the handler.
SysTickClock* volatile active_clock = nullptr;  // freestanding-allow(mutable-global): ISR context

}  // namespace

SysTickClock::SysTickClock(std::uint32_t core_hz, std::uint32_t tick_period_us)
    : core_hz_(core_hz), period_us_(tick_period_us) {
  const std::uint64_t counts = static_cast<std::uint64_t>(core_hz) * tick_period_us / 1000000u;
  if (counts >= 2 && counts - 1u <= reg::kSysTickMaxReload) {
    reload_ = static_cast<std::uint32_t>(counts - 1u);
  }
}

bool SysTickClock::start() {
  if (!valid()) return false;
  reg::at(reg::kSysTickCsr) = 0;  // off while it is reprogrammed
  active_clock = this;
  ticks_ = 0;
  // Lowest priority for SysTick (SHPR3 bits 31..24): it never delays another handler.
  reg::at(reg::kScbShpr3) = reg::at(reg::kScbShpr3) | 0xFF000000u;
  reg::at(reg::kSysTickRvr) = reload_;
  reg::at(reg::kSysTickCvr) = 0;  // any write clears the counter: it reloads on the next count
  reg::at(reg::kSysTickCsr) =
      reg::kSysTickProcessorClock | reg::kSysTickInterrupt | reg::kSysTickEnable;
  return true;
}

void SysTickClock::stop() {
  reg::at(reg::kSysTickCsr) = 0;
  if (active_clock == this) active_clock = nullptr;
}

std::uint64_t SysTickClock::counts() const {
  // The counter runs 0 (right after start()), R, R-1, ..., 1, 0, R, ... with R = reload_; the
  // move to 0 pends the interrupt that advances ticks_. So at count value v, after T moves to
  // 0, the clock has advanced T * (R + 1) counts, plus R + 1 - v unless v is 0 itself.
  //
  // The tick count and the counter are read together, again if an interrupt came in between.
  // A move to 0 whose interrupt is still pending counts too, if it came before the counter was
  // read: then the counter reads 0 or has just reloaded (high); a low value means it came
  // after (the reads are a few instructions apart, the period is long).
  Tick before = 0;
  Tick after = 0;
  std::uint32_t v = 0;
  bool pending = false;
  do {
    before = ticks_;
    v = reg::at(reg::kSysTickCvr);
    pending = (reg::at(reg::kScbIcsr) & reg::kIcsrPendSysTick) != 0;
    after = ticks_;
  } while (before != after);
  std::uint64_t moves = before;
  if (pending && (v == 0 || v > reload_ / 2u)) ++moves;
  const std::uint64_t period = static_cast<std::uint64_t>(reload_) + 1u;
  return moves * period + (v == 0 ? 0u : period - v);
}

}  // namespace swarm::hal::cortex_m

extern "C" void SysTick_Handler() {
  swarm::hal::cortex_m::SysTickClock* const clock = swarm::hal::cortex_m::active_clock;
  if (clock != nullptr) clock->on_interrupt();
}
