// Reset handler, vector table and default exception handlers (see startup.hpp).
#include "hal/cortex_m/startup.hpp"

#include <array>
#include <cstddef>
#include <cstdint>

#include "hal/cortex_m/registers.hpp"

// Addresses defined by the linker script (ld/*.ld). Declared const because only their
// addresses are used: the memory behind them is written through integer addresses, outside
// the C++ object model, before any object exists.
extern "C" {
extern const std::uint32_t swarm_data_load;
extern const std::uint32_t swarm_data_start;
extern const std::uint32_t swarm_data_end;
extern const std::uint32_t swarm_bss_start;
extern const std::uint32_t swarm_bss_end;
extern const std::uint32_t swarm_stack_bottom;
extern const std::uint32_t swarm_stack_top;
extern const std::uint32_t swarm_init_array_start;
extern const std::uint32_t swarm_init_array_end;
}

namespace {

constexpr std::uint32_t kStackPaint = 0x5717C0DEu;

std::uintptr_t address_of(const std::uint32_t& linker_symbol) {
  return reinterpret_cast<std::uintptr_t>(&linker_symbol);
}

volatile std::uint32_t* words(std::uintptr_t address) {
  return reinterpret_cast<volatile std::uint32_t*>(address);
}

}  // namespace

namespace swarm::hal::cortex_m {

std::uint32_t stack_size_bytes() {
  return static_cast<std::uint32_t>(address_of(swarm_stack_top) - address_of(swarm_stack_bottom));
}

std::uint32_t stack_used_bytes() {
  const std::uintptr_t bottom = address_of(swarm_stack_bottom);
  const std::uintptr_t top = address_of(swarm_stack_top);
  std::uintptr_t a = bottom;
  while (a < top && *words(a) == kStackPaint) a += 4;
  return static_cast<std::uint32_t>(top - a);
}

}  // namespace swarm::hal::cortex_m

extern "C" {

[[noreturn]] void Reset_Handler();
void Default_Handler();
void NMI_Handler() __attribute__((weak, alias("Default_Handler")));
void HardFault_Handler() __attribute__((weak, alias("Default_Handler")));
void MemManage_Handler() __attribute__((weak, alias("Default_Handler")));
void BusFault_Handler() __attribute__((weak, alias("Default_Handler")));
void UsageFault_Handler() __attribute__((weak, alias("Default_Handler")));
void SVC_Handler() __attribute__((weak, alias("Default_Handler")));
void DebugMon_Handler() __attribute__((weak, alias("Default_Handler")));
void PendSV_Handler() __attribute__((weak, alias("Default_Handler")));
void SysTick_Handler() __attribute__((weak, alias("Default_Handler")));
void IRQ_Handler() __attribute__((weak, alias("Default_Handler")));

// An exception nobody handles: stop here, where a debugger finds it.
void Default_Handler() {
  for (;;) asm volatile("bkpt 0" ::: "memory");
}

// A pure virtual function called through a half-built object. Defined here so that
// libsupc++'s version (std::terminate, the verbose handler, the demangler and malloc) never
// enters an image.
void __cxa_pure_virtual() {
  for (;;) asm volatile("bkpt 0" ::: "memory");
}

// The images have no heap. If an allocator is linked in all the same (mcu.no_heap_elf fails
// such an image and names what pulled it in), it gets this instead of newlib's sbrk, which
// would hand out the memory above .bss, the stack: every request fails, malloc returns null.
// Unreferenced, --gc-sections drops it, so it is in an ELF only together with an allocator.
void* _sbrk(std::ptrdiff_t) {
  return reinterpret_cast<void*>(static_cast<std::uintptr_t>(-1));
}

void Reset_Handler() {
  using namespace swarm::hal::cortex_m;
  // 1. FPU before any float instruction: the compiler may use FPU registers anywhere after.
  reg::at(reg::kScbCpacr) = reg::at(reg::kScbCpacr) | reg::kCpacrFpuFullAccess;
  reg::data_sync_barrier();
  reg::instruction_sync_barrier();

  // 2. Initialised data from its load address in flash; zero-initialised data.
  const std::uintptr_t data_end = address_of(swarm_data_end);
  for (std::uintptr_t d = address_of(swarm_data_start), s = address_of(swarm_data_load);
       d < data_end; d += 4, s += 4) {
    *words(d) = *words(s);
  }
  const std::uintptr_t bss_end = address_of(swarm_bss_end);
  for (std::uintptr_t d = address_of(swarm_bss_start); d < bss_end; d += 4) *words(d) = 0;

  // 3. Paint the stack below this frame (with a margin for the frame itself).
  std::uintptr_t sp = 0;
  asm volatile("mov %0, sp" : "=r"(sp));
  for (std::uintptr_t a = address_of(swarm_stack_bottom); a + 64 < sp; a += 4) {
    *words(a) = kStackPaint;
  }

  // 4. Static constructors.
  using Constructor = void (*)();
  const std::uintptr_t init_end = address_of(swarm_init_array_end);
  for (std::uintptr_t p = address_of(swarm_init_array_start); p < init_end;
       p += sizeof(Constructor)) {
    (*reinterpret_cast<const Constructor*>(p))();
  }

  // 5. The image.
  (void)swarm_image_main();
  for (;;) asm volatile("wfi" ::: "memory");
}

}  // extern "C"

namespace swarm::hal::cortex_m::detail {

using Handler = void (*)();
inline constexpr std::size_t kExternalInterrupts = 32;

struct VectorTable {
  const void* initial_stack_pointer;
  std::array<Handler, 15 + kExternalInterrupts> handlers;
};

constexpr std::array<Handler, 15 + kExternalInterrupts> handlers() {
  std::array<Handler, 15 + kExternalInterrupts> h{};
  h[0] = Reset_Handler;  // exception 1
  h[1] = NMI_Handler;
  h[2] = HardFault_Handler;
  h[3] = MemManage_Handler;
  h[4] = BusFault_Handler;
  h[5] = UsageFault_Handler;
  // exceptions 7..10 reserved
  h[10] = SVC_Handler;
  h[11] = DebugMon_Handler;
  // exception 13 reserved
  h[13] = PendSV_Handler;
  h[14] = SysTick_Handler;  // exception 15
  for (std::size_t i = 15; i < h.size(); ++i) h[i] = IRQ_Handler;
  return h;
}

}  // namespace swarm::hal::cortex_m::detail

// At address 0 (linker script: KEEP(*(.isr_vector)) first in flash).
extern "C" [[gnu::used,
             gnu::section(".isr_vector")]] constinit const swarm::hal::cortex_m::detail::VectorTable
    swarm_vector_table{&swarm_stack_top, swarm::hal::cortex_m::detail::handlers()};
