#include "sim_host/can_bus.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <random>
#include <string>
#include <tuple>
#include <vector>

#include "can_protocol/bus_timing.hpp"
#include "can_protocol/identifier.hpp"

namespace swarm::sim {
namespace {

using can::Frame;
using can::MessageType;
using hal::sim::SimCanPort;

constexpr std::uint64_t kTick = 20'000'000;  // 20 ms

// --- independent references for the tests ------------------------------------------------------

// CRC-15/CAN as polynomial long division: the remainder of M(x)*x^15 mod
// G(x) = x^15 + x^14 + x^10 + x^8 + x^7 + x^4 + x^3 + 1 (0xC599 with the x^15 term).
std::uint16_t reference_crc15(const std::string& bits) {
  std::uint32_t reg = 0;
  const std::string padded = bits + std::string(15, '0');
  for (const char c : padded) {
    reg = (reg << 1) | (c == '1' ? 1u : 0u);
    if ((reg & 0x8000u) != 0) reg ^= 0xC599u;
  }
  return static_cast<std::uint16_t>(reg & 0x7FFFu);
}

std::string to_bits(std::uint32_t value, int count) {
  std::string s;
  for (int i = count - 1; i >= 0; --i) s.push_back(((value >> i) & 1u) != 0 ? '1' : '0');
  return s;
}

std::vector<std::uint8_t> as_vector(const std::string& bits) {
  std::vector<std::uint8_t> v;
  for (const char c : bits) v.push_back(c == '1' ? 1 : 0);
  return v;
}

Frame ext_frame(std::uint32_t id, std::uint8_t dlc = 8, std::uint8_t fill = 0x55) {
  Frame f;
  f.id = id;
  f.extended = true;
  f.dlc = dlc;
  for (std::uint8_t i = 0; i < dlc; ++i) f.data[i] = static_cast<std::uint8_t>(fill + i);
  return f;
}

Frame std_frame(std::uint32_t id, std::uint8_t dlc = 0) {
  Frame f;
  f.id = id;
  f.extended = false;
  f.dlc = dlc;
  return f;
}

std::uint64_t ns_of(const Frame& f, std::uint32_t bitrate) {
  return bits_to_ns(frame_bits(f), bitrate);
}

struct Nodes {
  explicit Nodes(std::size_t n) : ports(n) {
    for (SimCanPort& p : ports) ptrs.push_back(&p);
  }
  std::vector<SimCanPort> ports;
  std::vector<SimCanPort*> ptrs;
};

// --- frame length
// ---------------------------------------------------------------------------------

TEST(FrameBits, Crc15MatchesCatalogueCheckValue) {
  // CRC-15/CAN in the reveng CRC catalogue: check value 0x059E over ASCII "123456789".
  std::string bits;
  for (const char c : std::string("123456789")) bits += to_bits(static_cast<std::uint8_t>(c), 8);
  EXPECT_EQ(reference_crc15(bits), 0x059E);
  EXPECT_EQ(can_crc15(as_vector(bits)), 0x059E);
}

TEST(FrameBits, StandardId000Dlc0HandDerived) {
  // SOF 0 | ID 000 0000 0000 | RTR 0 | IDE 0 | r0 0 | DLC 0000: 19 dominant bits. The CRC of an
  // all-zero message with a zero initial register is 0, so the CRC sequence adds 15 more: 34
  // zeros from SOF to the end of the CRC. Stuffing inserts a recessive bit after every fifth
  // dominant one (the stuff bit starts a run of its own, the next zero ends it): after data
  // bits 5, 10, 15, 20, 25, 30 -> 6 stuff bits, the last 4 zeros need none.
  //   00000 1 00000 1 00000 1 00000 1 00000 1 00000 1 0000          40 bits
  // then CRC delimiter 1, ACK slot 0 (acknowledged), ACK delimiter 1, EOF 1111111, IFS 111:
  // 40 + 13 = 53 bits.
  const Frame f = std_frame(0x000, 0);
  EXPECT_EQ(reference_crc15(std::string(19, '0')), 0);
  std::uint32_t stuff = 0;
  EXPECT_EQ(frame_bits(f, &stuff), 53u);
  EXPECT_EQ(stuff, 6u);
  EXPECT_EQ(frame_wire_bits(f), "00000100000100000100000100000100000100001011111111111");
}

TEST(FrameBits, StandardId7FFDlc0HandDerived) {
  // Unstuffed SOF..DLC: 0 | 111 1111 1111 | 0 | 0 | 0 | 0000 = "0111111111110000000" (19).
  // CRC-15 of that (long division above): 0x272F = 010 0111 0010 1111.
  // Stuffing, left to right:
  //   SOF 0, ID bits 10..6 = 11111            -> five 1s: stuff 0
  //   ID bits 5..1 = 11111 (after the stuff 0, a fresh run of 1s) -> stuff 0
  //   ID bit 0 = 1 (run 1), RTR IDE r0 DLC3 DLC2 = 00000 -> stuff 1
  //   DLC1 DLC0 = 00, CRC 0 1 00 111 00 1 0 1111: longest run 4 (the 00+0 run is 3) -> none
  //   => 0 11111 0 11111 0 1 00000 1 00 010011100101111   = 34 + 3 = 37 bits
  // + trailer 1 0 1 1111111 111 = 50 bits.
  const Frame f = std_frame(0x7FF, 0);
  EXPECT_EQ(reference_crc15("0111111111110000000"), 0x272F);
  std::uint32_t stuff = 0;
  EXPECT_EQ(frame_bits(f, &stuff), 50u);
  EXPECT_EQ(stuff, 3u);
  EXPECT_EQ(frame_wire_bits(f),
            "0111110111110100000100010011100101111"
            "1011111111111");
}

TEST(FrameBits, StandardId078Dlc0StuffBitStartsARun) {
  // ID 0x078 = 000 0111 1000. Unstuffed SOF..DLC: 0 | 00001111000 | 000 | 0000
  // = "0000011110000000000"; CRC-15 = 0x7D65 = 111 1101 0110 0101.
  //   SOF + ID 10..7 = 00000                 -> stuff 1
  //   ID 6..3 = 1111: with the stuff bit that is five 1s -> stuff 0 (a controller that did
  //                   not count stuff bits would send no stuff bit here)
  //   ID 2..0 000 + RTR 0: with the stuff 0, five 0s     -> stuff 1
  //   IDE r0 DLC3 DLC2 DLC1 = 00000          -> stuff 1
  //   DLC0 0, CRC 11111                      -> stuff 0
  //   CRC rest 0101100101: the 0 joins the stuff 0 (2), then nothing reaches five
  //   => 00000 1 1111 0 0000 1 00000 1 0 11111 0 0101100101 = 34 + 5 = 39 bits
  // + trailer 1 0 1 1111111 111 = 52 bits.
  const Frame f = std_frame(0x078, 0);
  EXPECT_EQ(reference_crc15("0000011110000000000"), 0x7D65);
  std::uint32_t stuff = 0;
  EXPECT_EQ(frame_bits(f, &stuff), 52u);
  EXPECT_EQ(stuff, 5u);
  EXPECT_EQ(frame_wire_bits(f),
            "00000"
            "1"
            "1111"
            "0"
            "0000"
            "1"
            "00000"
            "1"
            "0"
            "11111"
            "0"
            "0101100101"
            "1011111111111");
}

TEST(FrameBits, ExtendedZeroIdZeroDataHandDerived) {
  // SOF 0 | base ID 0 x11 | SRR 1 | IDE 1 | ID ext 0 x18 | RTR 0 | r1 0 | r0 0 | DLC 1000 |
  // 64 zero data bits | CRC. Stuffing, run by run (a stuff bit starts a new run):
  //   SOF + 11 ID bits = 12 zeros: 00000 1 00000 1 00      -> 2 stuff, run "00"
  //   SRR IDE = 11                                        -> run of two 1s
  //   18 + RTR r1 r0 = 21 zeros: (00000 1) x4, 0          -> 4 stuff, run "0"
  //   DLC 1 000                                           -> run "000"
  //   data: 00 completes five -> stuff, then 62 zeros = 12 x (00000 1) + 00 -> 13 stuff
  //   CRC 0x3DAF = 011110110101111 after the run "00": 0 makes it 3, then 1111 (4), 0, 11,
  //   0, 1, 0, 1111: never five                           -> 0 stuff
  // 2 + 4 + 13 = 19 stuff bits; 54 + 64 + 19 + 13 = 150 bits.
  Frame zero = ext_frame(0, 8, 0);
  zero.data.fill(0);
  const std::string unstuffed = "0" + std::string(11, '0') + "11" + std::string(18, '0') + "000" +
                                "1000" + std::string(64, '0');
  EXPECT_EQ(reference_crc15(unstuffed), 0x3DAF);
  std::uint32_t stuff = 0;
  EXPECT_EQ(frame_bits(zero, &stuff), 150u);
  EXPECT_EQ(stuff, 19u);
  EXPECT_LE(frame_bits(zero), can::worst_case_frame_bits(true, 8));
  EXPECT_GT(frame_bits(zero), can::unstuffed_frame_bits(true, 8) + 15);  // "many" stuff bits
}

TEST(FrameBits, RandomFramesWithinBoundsAndDestuffBack) {
  std::mt19937 gen(12345);  // mt19937's sequence is fixed by the standard
  for (int n = 0; n < 3000; ++n) {
    Frame f;
    f.extended = (gen() & 1u) != 0;
    f.id = static_cast<std::uint32_t>(gen()) & (f.extended ? 0x1FFFFFFFu : 0x7FFu);
    f.dlc = static_cast<std::uint8_t>(gen() % 9);
    const int style = static_cast<int>(gen() % 3);  // random, all zeros, all ones
    for (std::uint8_t i = 0; i < f.dlc; ++i) {
      f.data[i] = style == 0 ? static_cast<std::uint8_t>(gen()) : style == 1 ? 0x00 : 0xFF;
    }
    std::uint32_t stuff = 0;
    const std::uint32_t bits = frame_bits(f, &stuff);
    ASSERT_LE(can::unstuffed_frame_bits(f.extended, f.dlc), bits);
    ASSERT_LE(bits, can::worst_case_frame_bits(f.extended, f.dlc));
    ASSERT_EQ(bits, can::unstuffed_frame_bits(f.extended, f.dlc) + stuff);

    const std::string wire = frame_wire_bits(f);
    ASSERT_EQ(wire.size(), bits);
    ASSERT_EQ(wire.substr(wire.size() - 13), "1011111111111");
    // Destuff the region SOF..CRC as a receiver does; it never holds six equal bits.
    const std::string region = wire.substr(0, wire.size() - 13);
    std::string plain;
    int run = 0;
    char last = 'x';
    for (std::size_t i = 0; i < region.size(); ++i) {
      const char c = region[i];
      run = c == last ? run + 1 : 1;
      last = c;
      ASSERT_LT(run, 6);
      plain.push_back(c);
      if (run == 5) {  // next is a stuff bit, which must be the complement
        ASSERT_LT(i + 1, region.size());
        ASSERT_NE(region[i + 1], c);
        ++i;
        last = region[i];
        run = 1;
      }
    }
    ASSERT_EQ(plain.size(), can::stuffed_region_bits(f.extended, f.dlc));
    ASSERT_EQ(reference_crc15(plain), 0) << "a message followed by its CRC leaves no remainder";
    // The fields read back.
    std::string expect = "0";
    if (f.extended) {
      expect += to_bits(f.id >> 18, 11) + "11" + to_bits(f.id & 0x3FFFF, 18) + "000";
    } else {
      expect += to_bits(f.id, 11) + "000";
    }
    expect += to_bits(f.dlc, 4);
    for (std::uint8_t i = 0; i < f.dlc; ++i) expect += to_bits(f.data[i], 8);
    ASSERT_EQ(plain.substr(0, expect.size()), expect);
  }
}

TEST(FrameBits, DurationInIntegerNanoseconds) {
  EXPECT_EQ(bits_to_ns(131, 1'000'000), 131'000u);
  EXPECT_EQ(bits_to_ns(131, 500'000), 262'000u);
  EXPECT_EQ(bits_to_ns(131, 125'000), 1'048'000u);
  EXPECT_EQ(bits_to_ns(131, 800'000), 163'750u);
  EXPECT_EQ(bits_to_ns(1, 3), 333'333'333u);  // 333333333.3 rounds down
  EXPECT_EQ(bits_to_ns(2, 3), 666'666'667u);  // 666666666.7 rounds up
}

// --- arbitration ------------------------------------------------------------------------------

TEST(Arbitration, BitByBitComparison) {
  EXPECT_TRUE(wins_arbitration(std_frame(0x100), std_frame(0x101)));
  EXPECT_FALSE(wins_arbitration(std_frame(0x101), std_frame(0x100)));
  EXPECT_FALSE(wins_arbitration(std_frame(0x100), std_frame(0x100)));  // tie
  EXPECT_TRUE(wins_arbitration(ext_frame(0x0C400005), ext_frame(0x0C400006)));
  EXPECT_FALSE(wins_arbitration(ext_frame(0x0C400005), ext_frame(0x0C400005)));
  // Same 11 leading bits: the standard frame's dominant RTR meets the recessive SRR.
  EXPECT_TRUE(wins_arbitration(std_frame(0x123), ext_frame(0x123u << 18)));
  EXPECT_FALSE(wins_arbitration(ext_frame(0x123u << 18), std_frame(0x123)));
  // Numerically the extended ID is larger, but its base ID 0x122 < 0x123 decides first.
  EXPECT_TRUE(wins_arbitration(ext_frame((0x122u << 18) | 0x3FFFF), std_frame(0x123)));
  EXPECT_TRUE(wins_arbitration(ext_frame(0x123u << 18), std_frame(0x124)));
  // Only the 11 or 29 identifier bits take part.
  EXPECT_FALSE(wins_arbitration(std_frame(0x923), std_frame(0x123)));
  EXPECT_FALSE(wins_arbitration(std_frame(0x123), std_frame(0x923)));
}

// The arbitration field as the '0'/'1' levels a node sends while it can still lose, laid out
// by hand from ISO 11898-1 (standard: ID[10:0] RTR IDE; extended: ID[28:18] SRR IDE ID[17:0]
// RTR), and the wired-AND rule applied bit by bit: the reference for the integer comparison.
std::string reference_arbitration_field(const Frame& f) {
  auto bits = [](std::uint32_t v, int n) {
    std::string s;
    for (int i = n - 1; i >= 0; --i) s.push_back(((v >> i) & 1u) != 0 ? '1' : '0');
    return s;
  };
  if (!f.extended) return bits(f.id & 0x7FFu, 11) + "00";
  const std::uint32_t id = f.id & 0x1FFFFFFFu;
  return bits(id >> 18, 11) + "11" + bits(id & 0x3FFFFu, 18) + "0";
}

bool reference_wins(const Frame& a, const Frame& b) {
  const std::string x = reference_arbitration_field(a);
  const std::string y = reference_arbitration_field(b);
  for (std::size_t i = 0; i < std::min(x.size(), y.size()); ++i) {
    if (x[i] != y[i]) return x[i] == '0';
  }
  return false;
}

TEST(Arbitration, AgreesWithBitByBitReferenceOnRandomPairs) {
  std::mt19937 gen(20261216);
  for (int n = 0; n < 20000; ++n) {
    Frame a, b;
    a.extended = (gen() & 1u) != 0;
    b.extended = (gen() & 1u) != 0;
    a.id = static_cast<std::uint32_t>(gen());  // unmasked: only the ID bits may count
    // Often the same leading bits, so that the later fields decide.
    b.id = (gen() % 4 == 0) ? static_cast<std::uint32_t>(gen()) : a.id ^ (1u << (gen() % 29));
    if (gen() % 8 == 0) b.id = a.id;
    if (a.extended != b.extended && gen() % 2 == 0) {  // same base ID across formats
      b.id = b.extended ? ((a.id & 0x7FFu) << 18) | (gen() & 0x3FFFFu) : (a.id >> 18) & 0x7FFu;
    }
    ASSERT_EQ(wins_arbitration(a, b), reference_wins(a, b))
        << std::hex << a.id << (a.extended ? "x" : "s") << " vs " << b.id
        << (b.extended ? "x" : "s");
  }
}

TEST(Arbitration, LowestIdFirstAcrossNodes) {
  Nodes n(3);
  // Node i sends as sender 3 - i, so port order and ID order are reversed.
  for (std::size_t i = 0; i < 3; ++i) {
    const auto sender = static_cast<can::NodeId>(3 - i);
    ASSERT_TRUE(n.ports[i].send(ext_frame(can::make_id(5, MessageType::AgentPose, sender))));
    ASSERT_TRUE(n.ports[i].send(ext_frame(can::make_id(2, MessageType::GapReport, sender))));
  }
  CanBus bus({1'000'000});
  std::vector<DeliveredFrame> out;
  bus.transfer(n.ptrs, 0, kTick, out);
  ASSERT_EQ(out.size(), 6u);
  for (std::size_t k = 1; k < out.size(); ++k) EXPECT_LT(out[k - 1].frame.id, out[k].frame.id);
  EXPECT_EQ(out[0].frame.id, can::make_id(2, MessageType::GapReport, 1));
  EXPECT_EQ(out[0].sender, 2u);
  EXPECT_EQ(out[5].frame.id, can::make_id(5, MessageType::AgentPose, 3));
  EXPECT_EQ(out[5].sender, 0u);
}

TEST(Arbitration, LowPriorityFrameWaitsWhileHigherArePending) {
  Nodes n(3);
  const Frame low = ext_frame(can::make_id(7, MessageType::Heartbeat, 1));
  ASSERT_TRUE(n.ports[0].send(low));
  for (std::uint8_t k = 0; k < 5; ++k) {
    ASSERT_TRUE(n.ports[1].send(ext_frame(can::make_id(0, MessageType::Sync, 0), 8, k)));
  }
  for (std::uint8_t k = 0; k < 3; ++k) {
    ASSERT_TRUE(n.ports[2].send(ext_frame(can::make_id(3, MessageType::AgentPose, 2), 8, k)));
  }
  CanBus bus({1'000'000});
  std::vector<DeliveredFrame> out;
  bus.transfer(n.ptrs, 0, kTick, out);
  ASSERT_EQ(out.size(), 9u);
  for (std::size_t k = 0; k < 5; ++k) EXPECT_EQ(out[k].sender, 1u);
  for (std::size_t k = 5; k < 8; ++k) EXPECT_EQ(out[k].sender, 2u);
  EXPECT_EQ(out[8].sender, 0u);
  EXPECT_EQ(out[8].frame, low);
  // It waited for all eight others: its start is the end of the eighth.
  EXPECT_EQ(bus.stats().max_queue_wait_ns, out[7].t_end_ns);
}

TEST(Arbitration, FifoAmongEqualIdsOfOneNode) {
  Nodes n(2);
  const std::uint32_t id = can::make_id(4, MessageType::ObstacleReport, 1);
  for (std::uint8_t k = 0; k < 6; ++k) ASSERT_TRUE(n.ports[0].send(ext_frame(id, 8, k * 16)));
  CanBus bus({1'000'000});
  std::vector<DeliveredFrame> out;
  bus.transfer(n.ptrs, 0, kTick, out);
  ASSERT_EQ(out.size(), 6u);
  for (std::uint8_t k = 0; k < 6; ++k) EXPECT_EQ(out[k].frame.data[0], k * 16);
}

TEST(Arbitration, StandardBeatsExtendedWithSameBaseOnTheBus) {
  Nodes n(2);
  ASSERT_TRUE(n.ports[0].send(ext_frame(0x123u << 18)));
  ASSERT_TRUE(n.ports[1].send(std_frame(0x123, 2)));
  CanBus bus({500'000});
  std::vector<DeliveredFrame> out;
  bus.transfer(n.ptrs, 0, kTick, out);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[0].sender, 1u);
  EXPECT_FALSE(out[0].frame.extended);
  EXPECT_EQ(out[1].sender, 0u);
}

// --- timing -------------------------------------------------------------------------------

TEST(Timing, EndTimesAreCumulativeFrameLengths) {
  Nodes n(3);
  const Frame a = ext_frame(can::make_id(1, MessageType::ReshapeCommand, 1), 8, 0x00);
  const Frame b = ext_frame(can::make_id(2, MessageType::GapReport, 2), 3, 0xF0);
  const Frame c = std_frame(0x7FF, 0);  // standard, but its base ID loses to both
  ASSERT_TRUE(n.ports[2].send(c));
  ASSERT_TRUE(n.ports[1].send(b));
  ASSERT_TRUE(n.ports[0].send(a));
  CanBus bus({500'000});
  std::vector<DeliveredFrame> out;
  const std::uint64_t ws = 7 * kTick;
  bus.transfer(n.ptrs, ws, ws + kTick, out);
  ASSERT_EQ(out.size(), 3u);
  EXPECT_EQ(out[0].frame, a);
  EXPECT_EQ(out[1].frame, b);
  EXPECT_EQ(out[2].frame, c);
  EXPECT_EQ(out[0].t_end_ns, ws + 2000ull * frame_bits(a));
  EXPECT_EQ(out[1].t_end_ns, out[0].t_end_ns + 2000ull * frame_bits(b));
  EXPECT_EQ(out[2].t_end_ns, out[1].t_end_ns + 2000ull * 50);  // the hand-derived 50 bits
}

TEST(Timing, SenderNeverReceivesItsOwnFrameOthersOnlyAfterTransfer) {
  Nodes n(3);
  const Frame f = ext_frame(can::make_id(3, MessageType::AgentPose, 1));
  ASSERT_TRUE(n.ports[0].send(f));
  for (const SimCanPort& p : n.ports) EXPECT_EQ(p.rx_depth(), 0u);  // nothing before the bus ran
  CanBus bus({1'000'000});
  std::vector<DeliveredFrame> out;
  bus.transfer(n.ptrs, 0, kTick, out);
  EXPECT_EQ(n.ports[0].rx_depth(), 0u);
  EXPECT_EQ(n.ports[0].tx_depth(), 0u);
  can::WireFrame got;
  EXPECT_FALSE(n.ports[0].receive(got));
  for (std::size_t i = 1; i < 3; ++i) {
    ASSERT_TRUE(n.ports[i].receive(got));
    EXPECT_EQ(got.classic(), f);
    EXPECT_FALSE(n.ports[i].receive(got));
  }
}

TEST(Timing, FrameInFlightAtWindowEndIsDeliveredByTheNextTransfer) {
  Nodes n(2);
  const Frame a = ext_frame(can::make_id(2, MessageType::GapReport, 1), 8, 1);
  const Frame b = ext_frame(can::make_id(5, MessageType::AgentPose, 1), 8, 2);
  ASSERT_TRUE(n.ports[0].send(a));
  ASSERT_TRUE(n.ports[0].send(b));
  CanBus bus({1'000'000});
  std::vector<DeliveredFrame> out;
  const std::uint64_t end_a = ns_of(a, 1'000'000);
  const std::uint64_t w1 = end_a + 10;  // b starts 10 ns before the window ends
  bus.transfer(n.ptrs, 0, w1, out);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].t_end_ns, end_a);
  EXPECT_TRUE(bus.in_flight());
  EXPECT_EQ(n.ports[1].rx_depth(), 1u);  // b not yet
  EXPECT_EQ(n.ports[0].tx_depth(), 0u);  // b is in the controller's shift register
  EXPECT_EQ(bus.stats().frames, 1u);
  EXPECT_DOUBLE_EQ(bus.stats().last_window_load, 1.0);

  out.clear();
  bus.transfer(n.ptrs, w1, w1 + kTick, out);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].frame, b);
  EXPECT_EQ(out[0].sender, 0u);
  EXPECT_EQ(out[0].t_end_ns, end_a + ns_of(b, 1'000'000));
  EXPECT_FALSE(bus.in_flight());
  EXPECT_EQ(n.ports[1].rx_depth(), 2u);
  EXPECT_EQ(n.ports[0].rx_depth(), 0u);
  EXPECT_EQ(bus.stats().busy_ns, end_a + ns_of(b, 1'000'000));
}

TEST(Timing, InFlightFrameSpanningSeveralShortWindows) {
  Nodes n(2);
  const Frame a = ext_frame(can::make_id(2, MessageType::GapReport, 1));
  ASSERT_TRUE(n.ports[0].send(a));
  CanBus bus({1'000'000});
  std::vector<DeliveredFrame> out;
  const std::uint64_t len = ns_of(a, 1'000'000);
  bus.transfer(n.ptrs, 0, 50'000, out);
  bus.transfer(n.ptrs, 50'000, 100'000, out);
  EXPECT_TRUE(out.empty());
  bus.transfer(n.ptrs, 100'000, 100'000 + kTick, out);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].t_end_ns, len);
  EXPECT_EQ(bus.stats().busy_ns, len);
}

TEST(Timing, FrameEndingExactlyAtWindowEndBelongsToThatWindow) {
  Nodes n(2);
  const Frame a = ext_frame(can::make_id(2, MessageType::GapReport, 1), 8, 1);
  const Frame b = ext_frame(can::make_id(5, MessageType::AgentPose, 1), 8, 2);
  ASSERT_TRUE(n.ports[0].send(a));
  ASSERT_TRUE(n.ports[0].send(b));
  CanBus bus({1'000'000});
  std::vector<DeliveredFrame> out;
  const std::uint64_t end_a = ns_of(a, 1'000'000);
  bus.transfer(n.ptrs, 0, end_a, out);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].t_end_ns, end_a);
  EXPECT_FALSE(bus.in_flight());  // b may not start at window_end
  EXPECT_EQ(n.ports[0].tx_depth(), 1u);
  out.clear();
  const std::uint64_t ws = end_a + 5'000;
  bus.transfer(n.ptrs, ws, ws + kTick, out);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].t_end_ns, ws + ns_of(b, 1'000'000));
}

TEST(Timing, BadWindowsAreRejected) {
  Nodes n(1);
  CanBus bus({1'000'000});
  std::vector<DeliveredFrame> out;
  EXPECT_THROW(bus.transfer(n.ptrs, 10, 5, out), std::invalid_argument);
  bus.transfer(n.ptrs, 0, kTick, out);
  EXPECT_THROW(bus.transfer(n.ptrs, kTick - 1, 2 * kTick, out), std::invalid_argument);
  EXPECT_THROW(CanBus({0}), std::invalid_argument);
}

// --- saturation and overflow ---------------------------------------------------------------------

TEST(Saturation, BacklogGoesInTheNextWindowAndTxOverflowIsCounted) {
  constexpr std::uint32_t kRate = 500'000;  // 20 ms = 10000 bit times, ~70 frames
  Nodes n(4);
  std::mt19937 gen(7);
  std::vector<Frame> all;
  for (std::size_t i = 0; i < 4; ++i) {
    for (std::size_t k = 0; k < hal::sim::kTxQueueCapacity; ++k) {
      const auto type = k % 2 == 0 ? MessageType::AgentPose : MessageType::AgentMotion;
      Frame f = ext_frame(
          can::make_id(static_cast<std::uint8_t>(k % 8), type, static_cast<can::NodeId>(i + 1)));
      for (auto& byte : f.data) byte = static_cast<std::uint8_t>(gen());
      ASSERT_TRUE(n.ports[i].send(f));
      all.push_back(f);
    }
  }
  EXPECT_FALSE(n.ports[0].send(ext_frame(can::make_id(0, MessageType::Sync, 1))));
  EXPECT_EQ(n.ports[0].counters().tx_dropped, 1u);

  CanBus bus({kRate});
  std::vector<DeliveredFrame> w1;
  bus.transfer(n.ptrs, 0, kTick, w1);
  EXPECT_LT(w1.size(), all.size());
  EXPECT_GT(w1.size(), 60u);
  std::uint64_t bits = 0;
  for (const DeliveredFrame& d : w1) bits += frame_bits(d.frame.classic());
  EXPECT_EQ(w1.back().t_end_ns, bits_to_ns(bits, kRate));
  EXPECT_LE(w1.back().t_end_ns, kTick);
  // Back to back to the end: what is left did not fit (one frame is in flight).
  EXPECT_TRUE(bus.in_flight());
  std::size_t queued = 0;
  for (const SimCanPort& p : n.ports) queued += p.tx_depth();
  EXPECT_EQ(w1.size() + queued + 1, all.size());
  EXPECT_DOUBLE_EQ(bus.stats().last_window_load, 1.0);
  EXPECT_EQ(bus.stats().tx_dropped, 1u);

  std::vector<DeliveredFrame> w2;
  bus.transfer(n.ptrs, kTick, 2 * kTick, w2);
  EXPECT_EQ(w1.size() + w2.size(), all.size());
  EXPECT_FALSE(bus.in_flight());
  // Every frame went exactly once, in non-decreasing priority as far as heads allow:
  // each port's frames leave in its own identifier order.
  std::vector<Frame> got;
  for (const auto* w : {&w1, &w2}) {
    for (const DeliveredFrame& d : *w) got.push_back(d.frame.classic());
  }
  auto by_id = [](const Frame& x, const Frame& y) {
    return std::tie(x.id, x.data) < std::tie(y.id, y.data);
  };
  std::vector<Frame> expected = all;
  std::sort(expected.begin(), expected.end(), by_id);
  std::vector<Frame> sorted_got = got;
  std::sort(sorted_got.begin(), sorted_got.end(), by_id);
  EXPECT_EQ(sorted_got, expected);
  // All queued at window 0, so the wait of the last one is its start time.
  const DeliveredFrame& last = w2.back();
  EXPECT_EQ(bus.stats().max_queue_wait_ns, last.t_end_ns - ns_of(last.frame.classic(), kRate));
  EXPECT_GT(bus.stats().max_queue_wait_ns, kTick);
  EXPECT_DOUBLE_EQ(bus.stats().max_window_load, 1.0);
}

TEST(Saturation, RxOverflowIsCountedByTheReceivingPort) {
  constexpr std::size_t kSenders = 9;  // 9 x 32 = 288 frames > kRxQueueCapacity = 256
  Nodes n(kSenders + 1);
  for (std::size_t i = 0; i < kSenders; ++i) {
    for (std::size_t k = 0; k < hal::sim::kTxQueueCapacity; ++k) {
      ASSERT_TRUE(n.ports[i].send(
          ext_frame(can::make_id(3, MessageType::AgentPose, static_cast<can::NodeId>(i + 1)))));
    }
  }
  CanBus bus({1'000'000});
  std::vector<DeliveredFrame> out;
  bus.transfer(n.ptrs, 0, 5 * kTick, out);
  ASSERT_EQ(out.size(), kSenders * hal::sim::kTxQueueCapacity);
  const SimCanPort& listener = n.ports[kSenders];
  EXPECT_EQ(listener.rx_depth(), hal::sim::kRxQueueCapacity);
  EXPECT_EQ(listener.counters().rx_dropped, 288u - 256u);
  for (std::size_t i = 0; i < kSenders; ++i) {
    EXPECT_EQ(n.ports[i].counters().rx_dropped, 0u);  // 288 - its own 32 = 256: just fits
  }
  EXPECT_EQ(bus.stats().rx_dropped, 32u);
  EXPECT_EQ(bus.stats().tx_dropped, 0u);
}

// --- external node -------------------------------------------------------------------------------

TEST(External, InjectedFramesCompeteAndReachEveryPort) {
  Nodes n(2);
  const Frame node_frame = ext_frame(can::make_id(2, MessageType::GapReport, 1));
  const Frame injected = ext_frame(can::make_id(0, MessageType::Sync, 0));
  const Frame injected_low = ext_frame(can::make_id(7, MessageType::Heartbeat, 0x7F));
  ASSERT_TRUE(n.ports[0].send(node_frame));
  CanBus bus({1'000'000, 2});
  ASSERT_TRUE(bus.inject(injected_low));
  ASSERT_TRUE(bus.inject(injected));
  EXPECT_FALSE(bus.inject(injected));  // capacity 2
  EXPECT_EQ(bus.stats().external_dropped, 1u);
  EXPECT_EQ(bus.stats().external_frames, 2u);
  EXPECT_EQ(bus.external_depth(), 2u);

  std::vector<DeliveredFrame> out;
  bus.transfer(n.ptrs, 0, kTick, out);
  ASSERT_EQ(out.size(), 3u);
  EXPECT_EQ(out[0].frame, injected);
  EXPECT_EQ(out[0].sender, kExternalSender);
  EXPECT_EQ(out[1].frame, node_frame);
  EXPECT_EQ(out[2].frame, injected_low);
  EXPECT_EQ(n.ports[0].rx_depth(), 2u);  // both injected frames
  EXPECT_EQ(n.ports[1].rx_depth(), 3u);  // everything
  EXPECT_EQ(bus.external_depth(), 0u);
  EXPECT_EQ(bus.stats().max_queue_wait_ns, out[1].t_end_ns);
}

TEST(External, TieWithAPortGoesToThePort) {
  Nodes n(1);
  const Frame f = ext_frame(can::make_id(2, MessageType::GapReport, 5), 8, 1);
  Frame g = f;
  g.data[0] = 99;
  ASSERT_TRUE(n.ports[0].send(f));
  CanBus bus({1'000'000});
  ASSERT_TRUE(bus.inject(g));
  std::vector<DeliveredFrame> out;
  bus.transfer(n.ptrs, 0, kTick, out);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[0].sender, 0u);
  EXPECT_EQ(out[1].sender, kExternalSender);
}

// --- statistics
// ------------------------------------------------------------------------------------

TEST(Stats, CountsBitsLoadWaitAndTypes) {
  Nodes n(3);
  const Frame a = ext_frame(can::make_id(0, MessageType::Sync, 0), 8, 0x00);
  const Frame b = ext_frame(can::make_id(3, MessageType::AgentPose, 1), 8, 0x10);
  const Frame c = ext_frame(can::make_id(3, MessageType::AgentPose, 2), 8, 0x20);
  ASSERT_TRUE(n.ports[0].send(a));
  ASSERT_TRUE(n.ports[1].send(b));
  ASSERT_TRUE(n.ports[2].send(c));
  CanBus bus({1'000'000});
  std::vector<DeliveredFrame> out;
  bus.transfer(n.ptrs, 0, kTick, out);

  std::uint32_t sa = 0, sb = 0, sc = 0;
  const std::uint64_t bits = frame_bits(a, &sa) + frame_bits(b, &sb) + frame_bits(c, &sc);
  const BusStats& s = bus.stats();
  EXPECT_EQ(s.frames, 3u);
  EXPECT_EQ(s.bits, bits);
  EXPECT_EQ(s.stuff_bits, std::uint64_t{sa} + sb + sc);
  EXPECT_EQ(s.busy_ns, bits * 1000);
  EXPECT_EQ(s.elapsed_ns, kTick);
  EXPECT_EQ(s.windows, 1u);
  EXPECT_DOUBLE_EQ(s.load(), static_cast<double>(bits * 1000) / kTick);
  EXPECT_DOUBLE_EQ(s.max_window_load, s.load());
  EXPECT_EQ(s.max_queue_wait_ns, (frame_bits(a) + frame_bits(b)) * 1000ull);  // c's start
  EXPECT_EQ(s.frames_by_type[static_cast<std::uint8_t>(MessageType::Sync)], 1u);
  EXPECT_EQ(s.frames_by_type[static_cast<std::uint8_t>(MessageType::AgentPose)], 2u);
  EXPECT_EQ(s.frames_by_type[static_cast<std::uint8_t>(MessageType::Heartbeat)], 0u);

  // An idle window halves the overall load and leaves the maximum.
  const double first = s.load();
  bus.transfer(n.ptrs, kTick, 2 * kTick, out);
  EXPECT_DOUBLE_EQ(bus.stats().load(), first / 2);
  EXPECT_DOUBLE_EQ(bus.stats().max_window_load, first);
  EXPECT_DOUBLE_EQ(bus.stats().last_window_load, 0.0);

  // A frame queued during the third tick waits from that window's start only.
  ASSERT_TRUE(n.ports[1].send(b));
  bus.transfer(n.ptrs, 2 * kTick, 3 * kTick, out);
  EXPECT_EQ(bus.stats().max_queue_wait_ns, (frame_bits(a) + frame_bits(b)) * 1000ull);
  EXPECT_EQ(out.back().t_end_ns, 2 * kTick + frame_bits(b) * 1000ull);
}

// --- determinism ---------------------------------------------------------------------------------

std::vector<DeliveredFrame> run_swarm(bool reverse_interleave) {
  constexpr std::size_t kNodes = 6;
  std::mt19937 gen(99);
  // Per node, the frames of three ticks: same contents for both runs.
  std::vector<std::vector<std::vector<Frame>>> plan(3, std::vector<std::vector<Frame>>(kNodes));
  const MessageType types[] = {MessageType::AgentPose, MessageType::AgentMotion,
                               MessageType::Heartbeat, MessageType::ObstacleReport};
  for (auto& tick : plan) {
    for (std::size_t i = 0; i < kNodes; ++i) {
      const std::size_t count = gen() % 20;
      for (std::size_t k = 0; k < count; ++k) {
        const MessageType t = types[gen() % 4];
        Frame f = ext_frame(
            can::make_id(static_cast<std::uint8_t>(gen() % 8), t, static_cast<can::NodeId>(i + 1)));
        for (auto& byte : f.data) byte = static_cast<std::uint8_t>(gen());
        tick[i].push_back(f);
      }
    }
  }
  Nodes n(kNodes);
  CanBus bus({500'000});
  EXPECT_TRUE(bus.inject(ext_frame(can::make_id(0, MessageType::Sync, 0))));
  std::vector<DeliveredFrame> out;
  for (std::size_t t = 0; t < plan.size(); ++t) {
    // Different interleavings of the same per-node sequences.
    std::size_t longest = 0;
    for (const auto& q : plan[t]) longest = std::max(longest, q.size());
    if (reverse_interleave) {
      for (std::size_t k = 0; k < longest; ++k) {
        for (std::size_t i = kNodes; i-- > 0;) {
          if (k < plan[t][i].size()) n.ports[i].send(plan[t][i][k]);
        }
      }
    } else {
      for (std::size_t i = 0; i < kNodes; ++i) {
        for (const Frame& f : plan[t][i]) n.ports[i].send(f);
      }
    }
    bus.transfer(n.ptrs, t * kTick, (t + 1) * kTick, out);
  }
  auto busy = [&] {
    return bus.in_flight() || std::any_of(n.ports.begin(), n.ports.end(),
                                          [](const SimCanPort& p) { return p.tx_pending(); });
  };
  for (std::size_t t = plan.size(); t < 20 && busy(); ++t) {
    bus.transfer(n.ptrs, t * kTick, (t + 1) * kTick, out);
  }
  EXPECT_FALSE(busy());
  return out;
}

TEST(Determinism, SameQueuesSameBusOrderWhateverTheEnqueueOrder) {
  const auto a = run_swarm(false);
  const auto b = run_swarm(true);
  ASSERT_GT(a.size(), 50u);
  EXPECT_EQ(a, b);
  EXPECT_EQ(a, run_swarm(false));
}

// An AgentPose of `node` with a random priority, length and fill, for the bus-equivalence
// tests below.
Frame random_pose(std::mt19937& rng, std::uint8_t node) {
  const auto priority = static_cast<std::uint8_t>(rng() % 8);
  const auto dlc = static_cast<std::uint8_t>(rng() % 9);
  return ext_frame(can::make_id(priority, MessageType::AgentPose, node), dlc,
                   static_cast<std::uint8_t>(rng()));
}

// A fault model that never does anything: with it installed transfer() takes the linear
// search over every queue head, without it the heap of heads.
class NoFaults final : public BusFaults {
 public:
  bool may_transmit(std::size_t, std::uint64_t) override { return true; }
  bool babble(std::size_t, std::uint64_t, can::Frame&) override { return false; }
  void babbled(std::size_t, std::uint64_t) override {}
  bool corrupted(std::size_t, std::uint64_t) override { return false; }
  bool lost(std::size_t, std::size_t, std::uint64_t) override { return false; }
  bool forced_bus_off(std::size_t, std::uint64_t) override { return false; }
  std::uint64_t next_babble_ns(std::size_t, std::uint64_t) override { return UINT64_MAX; }
  std::uint64_t restart_ns(std::size_t, std::uint64_t) override { return 0; }
};

TEST(Arbitration, HeapOfHeadsPicksWhatTheLinearSearchPicks) {
  // Many nodes whose queues hold identical arbitration fields across nodes (ties go to the
  // lower index), standard frames against extended ones with the same base ID, injected
  // frames, ports off the bus, and windows short enough that queues carry over.
  constexpr std::size_t kNodes = 40;
  Nodes a(kNodes), b(kNodes);
  for (const std::size_t off : {3u, 17u, 39u}) a.ptrs[off] = b.ptrs[off] = nullptr;
  CanBus bus_a(CanBusConfig{500'000, 256}), bus_b(CanBusConfig{500'000, 256});
  NoFaults inert;
  bus_a.set_faults(&inert);
  std::mt19937 rng(23);
  const auto random_frame = [&rng]() {
    Frame f;
    switch (rng() % 4) {
      case 0:  // a few identifiers shared by every node: ties
        f = ext_frame(can::make_id(static_cast<std::uint8_t>(rng() % 2), MessageType::AgentPose, 9),
                      static_cast<std::uint8_t>(rng() % 9), static_cast<std::uint8_t>(rng()));
        break;
      case 1:  // standard frames, some with the base ID of the extended ones
        f = std_frame(rng() % 2 == 0 ? (can::make_id(0, MessageType::AgentPose, 9) >> 18)
                                     : static_cast<std::uint32_t>(rng() % 0x800),
                      static_cast<std::uint8_t>(rng() % 9));
        break;
      default:
        f = random_pose(rng, static_cast<std::uint8_t>(1 + rng() % 120));
    }
    return f;
  };
  std::vector<DeliveredFrame> da, db;
  constexpr std::uint64_t kWindow = 2'000'000;  // some 8 to 16 frames
  for (std::uint64_t w = 0; w < 150; ++w) {
    for (std::size_t i = 0; i < kNodes; ++i) {
      const auto count = rng() % 3 == 0 ? rng() % 4 : 0;
      for (unsigned k = 0; k < count; ++k) {
        const Frame f = random_frame();
        ASSERT_EQ(a.ports[i].send(f), b.ports[i].send(f));
      }
    }
    if (rng() % 5 == 0) {
      const Frame f = random_frame();
      ASSERT_EQ(bus_a.inject(f), bus_b.inject(f));
    }
    da.clear();
    db.clear();
    bus_a.transfer(a.ptrs, w * kWindow, (w + 1) * kWindow, da);
    bus_b.transfer(b.ptrs, w * kWindow, (w + 1) * kWindow, db);
    ASSERT_EQ(da, db) << "window " << w;
    for (std::size_t i = 0; i < kNodes; ++i) {
      ASSERT_EQ(a.ports[i].tx_depth(), b.ports[i].tx_depth());
      can::WireFrame x, y;
      while (a.ports[i].receive(x)) {
        ASSERT_TRUE(b.ports[i].receive(y));
        ASSERT_TRUE(x == y);
      }
      ASSERT_FALSE(b.ports[i].receive(y));
    }
  }
  EXPECT_EQ(bus_a.stats().max_queue_wait_ns, bus_b.stats().max_queue_wait_ns);
  EXPECT_GT(bus_a.stats().frames, 1000u);
  EXPECT_GT(bus_a.stats().max_queue_wait_ns, kWindow);  // queues did carry over
}

TEST(DeferredDelivery, SameReceiveQueuesAndCountsAsTransfer) {
  // Simulation::finish_tick() spreads the receive side over its threads; each receiver must
  // see what transfer() gives it: the same frames in the same order, a full queue dropping the
  // same ones, nothing to the sender, nothing to a port that is off the bus (nullptr), a frame
  // still in flight at the window's end delivered by the next window.
  constexpr std::size_t kNodes = 6;
  Nodes a(kNodes), b(kNodes);
  CanBus bus_a(CanBusConfig{1'000'000, 256}), bus_b(CanBusConfig{1'000'000, 256});
  a.ptrs[4] = nullptr;
  b.ptrs[4] = nullptr;
  std::mt19937 rng(7);
  std::vector<DeliveredFrame> da, db;
  constexpr std::uint64_t kWindow = 500'000;  // a few frames: some still in flight at its end
  unsigned in_flight = 0;
  for (std::uint64_t w = 0; w < 80; ++w) {
    for (std::size_t i = 0; i < kNodes; ++i) {
      const auto count = rng() % 4;
      for (unsigned k = 0; k < count; ++k) {
        const Frame f = random_pose(rng, static_cast<std::uint8_t>(i + 1));
        ASSERT_EQ(a.ports[i].send(f), b.ports[i].send(f));
      }
    }
    // Receiver 5 never reads: its queue fills and drops.
    for (std::size_t i = 0; i + 1 < kNodes; ++i) {
      can::WireFrame x;
      if (w % 3 == 0) {
        while (a.ports[i].receive(x)) {
        }
        while (b.ports[i].receive(x)) {
        }
      }
    }
    da.clear();
    db.clear();
    bus_a.transfer(a.ptrs, w * kWindow, (w + 1) * kWindow, da);
    ASSERT_TRUE(bus_b.transfer_deferred(b.ptrs, w * kWindow, (w + 1) * kWindow, db));
    for (std::size_t i = kNodes; i-- > 0;) CanBus::deliver(b.ptrs, i, db, 0);  // any order
    bus_b.finish_delivery(b.ptrs);
    ASSERT_EQ(da.size(), db.size());
    for (std::size_t i = 0; i < kNodes; ++i) {
      ASSERT_EQ(a.ports[i].rx_depth(), b.ports[i].rx_depth()) << "window " << w << " node " << i;
      for (std::size_t k = 0; k < a.ports[i].rx_depth(); ++k)
        ASSERT_TRUE(a.ports[i].rx_frame(k) == b.ports[i].rx_frame(k));
      EXPECT_EQ(a.ports[i].counters().rx_dropped, b.ports[i].counters().rx_dropped);
    }
    EXPECT_EQ(bus_a.stats().rx_dropped, bus_b.stats().rx_dropped);
    EXPECT_EQ(bus_a.stats().frames, bus_b.stats().frames);
    ASSERT_EQ(bus_a.in_flight(), bus_b.in_flight());
    in_flight += bus_a.in_flight() ? 1u : 0u;
  }
  EXPECT_GT(in_flight, 0u);
  EXPECT_GT(bus_a.stats().rx_dropped, 0u);  // the full-queue case took part
  EXPECT_GT(bus_a.stats().frames, 100u);
}

TEST(TimedQueue, SameBusWithFramesTimedAheadAsWithout) {
  // Simulation times each node's queued frames in its parallel controller loop
  // (CanBus::time_queue); transfer() must then carry exactly what it carries without: the same
  // frames, senders, end times and bit counts, also when a timed frame has left the queue,
  // when frames were queued after the timing, for a node never timed, and for more queued
  // frames than time_queue keeps.
  constexpr std::size_t kNodes = 6;
  Nodes a(kNodes), b(kNodes);
  CanBus bus_a(CanBusConfig{500'000, 256}), bus_b(CanBusConfig{500'000, 256});
  bus_b.reserve_timing(kNodes - 1);  // node 5 has no entry: always timed by transfer()
  std::mt19937 rng(11);
  std::vector<DeliveredFrame> da, db;
  constexpr std::uint64_t kWindow = 700'000;
  for (std::uint64_t w = 0; w < 120; ++w) {
    for (std::size_t i = 0; i < kNodes; ++i) {
      const auto count = rng() % 7;
      for (unsigned k = 0; k < count; ++k) {
        const Frame f = random_pose(rng, static_cast<std::uint8_t>(i + 1));
        ASSERT_EQ(a.ports[i].send(f), b.ports[i].send(f));
        if (rng() % 3 == 0) bus_b.time_queue(b.ports[i], i);  // some frames come after
      }
      if (rng() % 4 != 0) bus_b.time_queue(b.ports[i], i);
    }
    da.clear();
    db.clear();
    bus_a.transfer(a.ptrs, w * kWindow, (w + 1) * kWindow, da);
    bus_b.transfer(b.ptrs, w * kWindow, (w + 1) * kWindow, db);
    ASSERT_EQ(da, db) << "window " << w;
    ASSERT_EQ(bus_a.stats().bits, bus_b.stats().bits);
    ASSERT_EQ(bus_a.stats().stuff_bits, bus_b.stats().stuff_bits);
    ASSERT_EQ(bus_a.stats().busy_ns, bus_b.stats().busy_ns);
    for (std::size_t i = 0; i < kNodes; ++i) {
      can::WireFrame x;
      while (a.ports[i].receive(x)) {
      }
      while (b.ports[i].receive(x)) {
      }
    }
  }
  EXPECT_GT(bus_a.stats().frames, 300u);
}

}  // namespace
}  // namespace swarm::sim
