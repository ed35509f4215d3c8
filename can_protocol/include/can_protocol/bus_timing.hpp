#pragma once
// Frame length on the wire for classic CAN, used for bus-load budgets
// (Davis, Burns, Bril, Lukkien 2007: "Controller Area Network schedulability analysis").
#include <cstdint>

namespace swarm::can {

// The bit rates the swarm's bus runs at (the one place they are stated; docs/PROTOCOL.md):
// the nominal rate (arbitration phase, classic frames; a scenario's [bus] bitrate_bps
// defaults to it) and the CAN FD data phase with bit-rate switch (BRS), which the secured
// frames use from ESI to the CRC delimiter.
inline constexpr std::uint32_t kNominalBitrateBps = 1'000'000;
inline constexpr std::uint32_t kDataBitrateBps = 2'000'000;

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

// CAN FD (ISO 11898-1:2015), every bit at the nominal rate (no bit-rate switch). Dynamic
// stuffing runs from SOF to the end of the data field: 41 bits before the data with a 29-bit
// identifier (SOF, base ID, SRR, IDE, ID extension, RRS, FDF, res, BRS, ESI, DLC), 22 with an
// 11-bit one. The CRC field has fixed stuff bits instead: stuff count (4 bits) and CRC-17 (up
// to 16 data bytes) or CRC-21, with a fixed stuff bit before it and after every 4 bits.
constexpr std::uint32_t fd_dynamic_region_bits(bool extended, std::uint8_t bytes) {
  return (extended ? 41u : 22u) + 8u * bytes;
}
constexpr std::uint32_t fd_crc_bits(std::uint8_t bytes) {
  return bytes <= 16 ? 17u : 21u;
}
// Stuff count + CRC + fixed stuff bits: 27 bits with CRC-17, 32 with CRC-21.
constexpr std::uint32_t fd_crc_field_bits(std::uint8_t bytes) {
  const std::uint32_t n = 4u + fd_crc_bits(bytes);
  return n + (n + 3u) / 4u;
}
constexpr std::uint32_t fd_unstuffed_frame_bits(bool extended, std::uint8_t bytes) {
  return fd_dynamic_region_bits(extended, bytes) + fd_crc_field_bits(bytes) + 13u;
}
constexpr std::uint32_t fd_worst_case_frame_bits(bool extended, std::uint8_t bytes) {
  const std::uint32_t g = fd_dynamic_region_bits(extended, bytes);
  return fd_unstuffed_frame_bits(extended, bytes) + (g - 1u) / 4u;
}

static_assert(fd_crc_field_bits(12) == 27 && fd_crc_field_bits(64) == 32);
static_assert(fd_unstuffed_frame_bits(true, 12) == 177);
static_assert(fd_worst_case_frame_bits(true, 12) == 211);
static_assert(unstuffed_frame_bits(true, 8) == 131);
static_assert(worst_case_frame_bits(true, 8) == 160);
static_assert(worst_case_frame_bits(false, 8) == 135);

}  // namespace swarm::can
