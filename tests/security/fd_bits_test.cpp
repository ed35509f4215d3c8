// sim_host/src/fd_frame_bits.cpp, the CAN FD bit counter of the bus-cost table: its stuffing walk
// against the simulator's classic bus model (the same rule on the classic frame's bits gives
// sim_host's stuff count for every message of the table), and the FD frame's fixed parts
// against bus_timing.hpp's formulas (ISO 11898-1:2015 field lengths).
#include "sim_host/fd_frame_bits.hpp"

#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "can_protocol/bus_timing.hpp"
#include "can_protocol/message_set.hpp"
#include "sim_host/can_bus.hpp"

namespace swarm::sim {
namespace {

void push(std::vector<std::uint8_t>& b, std::uint32_t value, std::uint32_t count) {
  for (std::uint32_t i = count; i-- > 0;) b.push_back(static_cast<std::uint8_t>((value >> i) & 1u));
}

TEST(FdBits, StuffingWalkMatchesTheSimulatorsClassicModel) {
  std::mt19937 rng(5);
  for (int k = 0; k < 2000; ++k) {
    can::Frame f;
    f.id = can::kMessages[k % can::kMessageCount].id_for(static_cast<can::NodeId>(rng() % 128));
    f.dlc = 8;
    for (auto& b : f.data) b = static_cast<std::uint8_t>(k % 7 == 0 ? 0 : rng());
    std::vector<std::uint8_t> bits;
    push(bits, 0, 1);
    push(bits, f.id >> 18, 11);
    push(bits, 0b11, 2);
    push(bits, f.id & 0x3FFFFu, 18);
    push(bits, 0, 3);  // RTR, r1, r0
    push(bits, 8, 4);
    for (const auto b : f.data) push(bits, b, 8);
    push(bits, sim::can_crc15(bits), 15);
    std::uint32_t sim_stuff = 0;
    const std::uint32_t total = sim::frame_bits(f, &sim_stuff);
    EXPECT_EQ(dynamic_stuff_bits(bits), sim_stuff) << k;
    EXPECT_EQ(total, bits.size() + sim_stuff + 13u) << k;
  }
}

TEST(FdBits, FixedFieldsAndBoundsOfTheSecuredFrame) {
  std::mt19937 rng(9);
  std::uint32_t lo = 1000, hi = 0;
  for (int k = 0; k < 5000; ++k) {
    std::vector<std::uint8_t> data(can::kSecuredFrameBytes);
    for (auto& b : data) b = static_cast<std::uint8_t>(k % 5 == 0 ? 0xFF * (k % 2) : rng());
    const std::uint32_t id =
        can::kMessages[k % can::kMessageCount].id_for(static_cast<can::NodeId>(rng() % 128));
    const FdBits b = fd_frame_bits(id, true, data, k % 2 == 0);
    EXPECT_EQ(b.total - b.stuff, can::fd_unstuffed_frame_bits(true, can::kSecuredFrameBytes));
    EXPECT_LE(b.total, can::fd_worst_case_frame_bits(true, can::kSecuredFrameBytes));
    EXPECT_EQ(b.total, b.arbitration + b.data_phase + b.after_data);
    lo = std::min(lo, b.total);
    hi = std::max(hi, b.total);
  }
  EXPECT_EQ(can::fd_unstuffed_frame_bits(true, 12), 177u);
  EXPECT_GT(hi, lo) << "stuffing depends on the content";
  // No data at all: 41 + 0 + 27 + 13, and an 11-bit identifier is 19 bits shorter.
  const FdBits empty = fd_frame_bits(0x1ABCDEF, true, {}, false);
  EXPECT_EQ(empty.total - empty.stuff, 81u);
  const FdBits std11 = fd_frame_bits(0x2AA, false, {}, false);
  EXPECT_EQ(std11.total - std11.stuff, 62u);
  // 20 data bytes take CRC-21: 5 more bits in the CRC field.
  std::vector<std::uint8_t> twenty(20, 0x55);
  const FdBits b20 = fd_frame_bits(0x1ABCDEF, true, twenty, false);
  EXPECT_EQ(b20.total - b20.stuff, 41u + 160u + 32u + 13u);
}

}  // namespace
}  // namespace swarm::sim
