#pragma once
// Frame length on the wire for classic CAN, used for bus-load budgets
// (Davis, Burns, Bril, Lukkien 2007: "Controller Area Network schedulability analysis").
#include <cstdint>

namespace swarm::can {

// Bits exposed to stuffing: SOF .. end of CRC field (54 for 29-bit IDs, 34 for 11-bit).
constexpr std::uint32_t stuffed_region_bits(bool extended, std::uint8_t dlc) {
  return (extended ? 54u : 34u) + 8u * dlc;
}

// Without any stuff bit, including the 3-bit interframe space: 131 bits for 8 bytes, 29-bit ID.
constexpr std::uint32_t unstuffed_frame_bits(bool extended, std::uint8_t dlc) {
  return stuffed_region_bits(extended, dlc) + 13u;
}

// Worst case with the maximum number of stuff bits: 160 bits for 8 bytes, 29-bit ID.
constexpr std::uint32_t worst_case_frame_bits(bool extended, std::uint8_t dlc) {
  const std::uint32_t g = stuffed_region_bits(extended, dlc);
  return g + 13u + (g - 1u) / 4u;
}

static_assert(unstuffed_frame_bits(true, 8) == 131);
static_assert(worst_case_frame_bits(true, 8) == 160);
static_assert(worst_case_frame_bits(false, 8) == 135);

}  // namespace swarm::can
