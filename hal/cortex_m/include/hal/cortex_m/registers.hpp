#pragma once
// The few ARMv7-M system registers the backend touches (ARMv7-M Architecture Reference
// Manual, System Control Space). Memory-mapped at fixed addresses on every Cortex-M3/M4/M7.
#include <cstdint>

namespace swarm::hal::cortex_m::reg {

inline volatile std::uint32_t& at(std::uintptr_t address) {
  return *reinterpret_cast<volatile std::uint32_t*>(address);
}

// SysTick
inline constexpr std::uintptr_t kSysTickCsr = 0xE000E010;  // control and status
inline constexpr std::uintptr_t kSysTickRvr = 0xE000E014;  // reload value (24 bits)
inline constexpr std::uintptr_t kSysTickCvr = 0xE000E018;  // current value (counts down)
inline constexpr std::uint32_t kSysTickEnable = 1u << 0;
inline constexpr std::uint32_t kSysTickInterrupt = 1u << 1;
inline constexpr std::uint32_t kSysTickProcessorClock = 1u << 2;  // CLKSOURCE: core clock
inline constexpr std::uint32_t kSysTickMaxReload = 0x00FFFFFFu;

// System control block
inline constexpr std::uintptr_t kScbIcsr = 0xE000ED04;   // interrupt control and state
inline constexpr std::uintptr_t kScbShpr3 = 0xE000ED20;  // priorities of PendSV, SysTick
inline constexpr std::uintptr_t kScbCpacr = 0xE000ED88;  // coprocessor access control
inline constexpr std::uint32_t kIcsrPendSysTick = 1u << 26;
inline constexpr std::uint32_t kCpacrFpuFullAccess = 0xFu << 20;  // CP10 and CP11

inline void data_sync_barrier() {
  asm volatile("dsb" ::: "memory");
}
inline void instruction_sync_barrier() {
  asm volatile("isb" ::: "memory");
}

}  // namespace swarm::hal::cortex_m::reg
