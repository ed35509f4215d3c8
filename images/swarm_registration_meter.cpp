// swarm_registration_meter: the Cortex-M cost of Turn-Back's registration, per piece of work.
// For queue-to-V problems of several sizes it runs the registration the leader runs
// (turn_back_params()) once piece by piece, reading the SysTick meter around each, and once
// in control-step shares of AgentConfig::registration_work_per_step units, and prints per
// stage the pieces, their work units and the SysTick counts they took. Under
// `qemu-system-arm -icount shift=0` a count is 40 instructions on the mps2 boards, so the
// lines say how many instructions a work unit costs on this core (tests/mcu,
// mcu.registration_work_meter, checks the bound docs/MCU.md states).
//
//   qemu-system-arm -M mps2-an386 -icount shift=0 -semihosting-config enable=on,target=native
//       -kernel swarm_registration_meter.elf
//
// Exit status 0, 70 on a hard fault.
#include <cstddef>
#include <cstdint>

#include "firmware/agent_config.hpp"
#include "firmware/capacities.hpp"
#include "firmware/formation.hpp"
#include "firmware/registration.hpp"
#include "hal/cortex_m/console_line.hpp"
#include "hal/cortex_m/semihosting.hpp"
#include "hal/cortex_m/static_slot.hpp"
#include "hal/cortex_m/systick_clock.hpp"

#ifndef SWARM_MCU_CORE_HZ
#error "SWARM_MCU_CORE_HZ (the processor clock of the board) must be defined by the build"
#endif

namespace swarm::registration_meter {

namespace sh = hal::cortex_m::semihosting;
using fw::Registration;
using Line = hal::cortex_m::ConsoleLine;

inline constexpr std::uint32_t kMeterPeriodUs = 100000;  // SysTick rarely interrupts a piece
inline constexpr int kStages = static_cast<int>(Registration::Stage::Done) + 1;

struct Problem {
  float src[2 * fw::kMaxAgents];
  float dst[2 * fw::kMaxAgents];
};

// The followers of a queue (8 m spacing, a deterministic lateral wiggle, a scrambled order)
// and their V slots 2..k+1 (the leader is not among the points, as in the firmware).
void queue_to_v(int k, Problem& p) {
  const fw::VShape v{};
  std::uint8_t order[fw::kMaxAgents];
  for (int i = 0; i < k; ++i) order[i] = static_cast<std::uint8_t>(i);
  std::uint32_t s = 12345u;
  for (int i = k - 1; i > 0; --i) {
    s = s * 1664525u + 1013904223u;
    const int j = static_cast<int>((s >> 8) % static_cast<std::uint32_t>(i + 1));
    const std::uint8_t t = order[i];
    order[i] = order[j];
    order[j] = t;
  }
  for (int i = 0; i < k; ++i) {
    const float q = static_cast<float>(order[i] + 1);
    p.src[2 * i] = -8.0f * q;
    p.src[2 * i + 1] = (order[i] % 2 == 0 ? 0.7f : -0.7f) * static_cast<float>(order[i] % 3);
    const fw::Offset o = fw::slot_offset(static_cast<std::uint8_t>(i + 2), v);
    p.dst[2 * i] = o.forward_m;
    p.dst[2 * i + 1] = o.left_m;
  }
}

template <typename T>
using Slot = hal::cortex_m::StaticSlot<T>;
constinit Slot<Registration> reg_slot{};  // freestanding-allow(mutable-global): image state
constinit Problem problem{};              // freestanding-allow(mutable-global): image state

void meter_size(int k, Registration& reg, hal::cortex_m::SysTickClock& clock) {
  queue_to_v(k, problem);
  const fw::RegistrationParams params = fw::turn_back_params();
  std::uint32_t pieces[kStages] = {};
  std::uint32_t units[kStages] = {};
  std::uint32_t counts[kStages] = {};
  reg.start(problem.src, problem.dst, static_cast<std::uint8_t>(k), params);
  while (!reg.done()) {
    const int stage = static_cast<int>(reg.stage());
    const std::uint64_t t0 = clock.counts();
    reg.run(1);  // exactly one piece
    const std::uint64_t t1 = clock.counts();
    ++pieces[stage];
    units[stage] += reg.last_run_work();
    counts[stage] += static_cast<std::uint32_t>(t1 - t0);
  }
  for (int st = 0; st < kStages; ++st) {
    if (pieces[st] == 0) continue;
    Line line;
    line << "registration_meter: k=" << static_cast<std::uint32_t>(k)
         << " stage=" << Registration::stage_name(static_cast<Registration::Stage>(st))
         << " pieces=" << pieces[st] << " units=" << units[st] << " counts=" << counts[st] << "\n";
    line.print();
  }

  // The leader's way: control-step shares of the configured budget.
  const std::uint32_t budget = fw::AgentConfig{}.registration_work_per_step;
  std::uint32_t steps = 0, max_counts = 0, max_units = 0, total_counts = 0;
  reg.start(problem.src, problem.dst, static_cast<std::uint8_t>(k), params);
  while (!reg.done()) {
    const std::uint64_t t0 = clock.counts();
    reg.run(budget);
    const std::uint32_t c = static_cast<std::uint32_t>(clock.counts() - t0);
    ++steps;
    total_counts += c;
    if (c > max_counts) max_counts = c;
    if (reg.last_run_work() > max_units) max_units = reg.last_run_work();
  }
  Line line;
  line << "registration_meter: k=" << static_cast<std::uint32_t>(k) << " budget=" << budget
       << " steps=" << steps << " units=" << reg.work() << " counts=" << total_counts
       << " max_step_counts=" << max_counts << " max_step_units=" << max_units << "\n";
  line.print();
}

}  // namespace swarm::registration_meter

extern "C" void HardFault_Handler() {
  swarm::hal::cortex_m::semihosting::write_console("swarm_registration_meter: HardFault\n");
  swarm::hal::cortex_m::semihosting::exit(70);
}

extern "C" int swarm_image_main() {
  using namespace swarm::registration_meter;
  swarm::hal::cortex_m::SysTickClock clock(SWARM_MCU_CORE_HZ, kMeterPeriodUs);
  if (!clock.start()) {
    sh::write_console("swarm_registration_meter: SysTick cannot run the meter period\n");
    sh::exit(2);
  }
  // The meter's own cost: an empty measurement, many times (in counts per 1000 readings).
  std::uint64_t empty = 0;
  for (int i = 0; i < 1000; ++i) {
    const std::uint64_t t0 = clock.counts();
    empty += clock.counts() - t0;
  }
  Line head;
  head << "registration_meter: core_hz=" << static_cast<std::uint32_t>(SWARM_MCU_CORE_HZ)
       << " empty_counts_per_1000=" << static_cast<std::uint32_t>(empty) << "\n";
  head.print();
  Registration& reg = reg_slot.make();
  for (int k : {4, 15, 31, 63}) {
    if (k <= static_cast<int>(swarm::fw::kMaxAgents)) meter_size(k, reg, clock);
  }
  clock.stop();
  sh::exit(0);
}
