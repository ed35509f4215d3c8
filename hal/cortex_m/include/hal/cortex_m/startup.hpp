#pragma once
// Start-up of the Cortex-M images (src/startup.cpp, linked as an object library so that the
// vector table is always in the image):
//
//   Reset_Handler   1. FPU on: CPACR grants CP10/CP11 full access, before any float code
//                   2. .data copied from flash, .bss zeroed
//                   3. the stack below the running frame painted (for stack_used_bytes())
//                   4. static constructors (.init_array), our own loop: no crt0, no _init
//                   5. swarm_image_main(); if it returns, the core sleeps forever
//
// The vector table is const and lives in flash at address 0: initial stack pointer, the 15
// system exceptions (SysTick at entry 15) and 32 external interrupts (the mps2 boards' count),
// every handler a weak alias of an endless loop that an image may override.
#include <cstdint>

// The image's entry point, called by Reset_Handler once memory is set up. (Not `main`: ISO
// C++ forbids calling main from the program, and the start-up is part of the program here.)
extern "C" int swarm_image_main();

namespace swarm::hal::cortex_m {

// Bytes of the stack ever used since reset: the painted words that were overwritten.
std::uint32_t stack_used_bytes();
// Bytes reserved for the stack by the linker script.
std::uint32_t stack_size_bytes();

}  // namespace swarm::hal::cortex_m
