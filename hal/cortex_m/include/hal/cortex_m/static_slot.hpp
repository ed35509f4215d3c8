#pragma once
// Zeroed static storage (.bss) for an object an image builds at run time: no load image in
// flash, and the size report (arm-none-eabi-size, tools/mcu_size_report.sh) accounts for it.
#include <cstddef>
#include <new>

namespace swarm::hal::cortex_m {

template <typename T>
struct StaticSlot {
  alignas(T) std::byte bytes[sizeof(T)];
  T& make() { return *new (bytes) T(); }
};

}  // namespace swarm::hal::cortex_m
