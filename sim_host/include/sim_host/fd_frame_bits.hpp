#pragma once
// Exact length on the wire of a CAN FD data frame (ISO 11898-1:2015), with its dynamic stuff
// bits counted from the frame's own bits, in the manner of the simulator's classic model
// (sim_host/src/can_bus.cpp, frame_bits): SOF to the end of the data field is stuffed
// dynamically (a complementary bit after 5 equal ones); the CRC field (stuff count, CRC-17 or
// CRC-21) has fixed stuff bits (bus_timing.hpp, fd_crc_field_bits) and needs no CRC value to
// be counted; CRC delimiter, ACK, EOF and interframe space follow unstuffed.
#include <cstdint>
#include <span>
#include <vector>

namespace swarm::sim {

struct FdBits {
  std::uint32_t total = 0;        // every bit, interframe space included
  std::uint32_t stuff = 0;        // dynamic stuff bits
  std::uint32_t arbitration = 0;  // SOF .. BRS, stuff bits there included: nominal rate
  std::uint32_t data_phase = 0;   // ESI .. CRC delimiter: the data rate when BRS is set
  std::uint32_t after_data = 0;   // ACK slot .. interframe space: nominal rate
};

// A 29-bit (extended) or 11-bit identifier, `bytes` data bytes (0..8, 12, 16, 20, 24, 32, 48,
// 64), BRS as given, ESI 0.
FdBits fd_frame_bits(std::uint32_t id, bool extended, std::span<const std::uint8_t> data, bool brs);

// Stuff bits the rule inserts into `bits` (values 0/1), the count and the position (index in
// `bits`) before which each is inserted appended to `at` when not null.
std::uint32_t dynamic_stuff_bits(std::span<const std::uint8_t> bits,
                                 std::vector<std::uint32_t>* at = nullptr);

}  // namespace swarm::sim
