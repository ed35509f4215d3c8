// CRC-8 SAE J1850, the 29-bit identifier layout, frame lengths and status names.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cstring>
#include <set>
#include <string>
#include <vector>

#include "can_protocol/bus_timing.hpp"
#include "can_protocol/crc8.hpp"
#include "can_protocol/identifier.hpp"
#include "can_protocol/message_set.hpp"
#include "can_protocol/signal_codec.hpp"
#include "can_protocol/status.hpp"
#include "test_util.hpp"

namespace swarm::can {
namespace {

TEST(Crc8, CheckValueOf123456789) {
  const char* s = "123456789";
  const auto* p = reinterpret_cast<const std::uint8_t*>(s);
  EXPECT_EQ(crc8_sae_j1850(p, 9), 0x4B);
  EXPECT_EQ(test::reference_crc8({p, p + 9}), 0x4B);
  static constexpr std::uint8_t kDigits[] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
  static_assert(crc8_sae_j1850(kDigits, 9) == 0x4B, "usable in constant expressions");
  static_assert(
      crc8_sae_j1850(kDigits, 9) ==
          (crc8_update(crc8_update(kCrc8Init, kDigits, 4), kDigits + 4, 5) ^ kCrc8FinalXor),
      "incremental CRC equals one-shot CRC");
}

// The table-driven register update equals the bitwise definition for every register value and
// every input byte: the whole domain of one step, so the table cannot change any frame's CRC.
TEST(Crc8, TableStepEqualsBitwiseStepOnEveryRegisterAndByte) {
  for (unsigned reg = 0; reg < 256; ++reg) {
    for (unsigned byte = 0; byte < 256; ++byte) {
      unsigned bitwise = reg ^ byte;
      for (int bit = 0; bit < 8; ++bit) {
        bitwise = ((bitwise & 0x80u) != 0 ? (bitwise << 1u) ^ 0x1Du : bitwise << 1u) & 0xFFu;
      }
      const auto b = static_cast<std::uint8_t>(byte);
      ASSERT_EQ(crc8_update(static_cast<std::uint8_t>(reg), &b, 1), bitwise) << reg << " " << byte;
    }
  }
}

// The CRC is affine in the identifier and the data, so two identifiers whose CRC agrees for
// one payload agree for every payload: a frame moved to such an identifier keeps a valid CRC.
// Measured over every valid identifier (each message type at its priority, senders 0..127),
// these are the pairs docs/PROTOCOL.md states; only the MAC of a secured frame
// (secured_frame.hpp) closes them.
TEST(Crc8, IdentifierPairsThatShareTheCrcForEveryPayload) {
  std::vector<std::uint32_t> ids;
  for (const MessageSpec& m : kMessages) {
    for (std::uint32_t node = 0; node <= kMaxNodeId; ++node) {
      ids.push_back(m.id_for(static_cast<NodeId>(node)));
    }
  }
  const std::array<std::uint8_t, kMaxDlc> zero{};
  std::array<std::uint8_t, kMaxDlc> other{};
  for (std::size_t i = 1; i < kMaxDlc; ++i) other[i] = static_cast<std::uint8_t>(0x5A + 37 * i);
  int pairs = 0;
  int agent_pairs = 0;  // both senders in 1..64
  int min_distance = 29;
  for (std::size_t a = 0; a < ids.size(); ++a) {
    for (std::size_t b = a + 1; b < ids.size(); ++b) {
      if (frame_crc(ids[a], zero) != frame_crc(ids[b], zero)) continue;
      ASSERT_EQ(frame_crc(ids[a], other), frame_crc(ids[b], other)) << "affine: any payload";
      ++pairs;
      const auto sa = sender_of(ids[a]);
      const auto sb = sender_of(ids[b]);
      if (sa >= 1 && sa <= 64 && sb >= 1 && sb <= 64) ++agent_pairs;
      min_distance = std::min(min_distance, std::popcount(ids[a] ^ ids[b]));
    }
  }
  EXPECT_EQ(ids.size(), 1024u);
  EXPECT_EQ(pairs, 1664);
  EXPECT_EQ(agent_pairs, 326);
  EXPECT_EQ(min_distance, 4);
  // The example of issue 12: AgentPose from node 24 and AgentMotion from node 64.
  EXPECT_EQ(frame_crc(find_spec(MessageType::AgentPose)->id_for(24), other),
            frame_crc(find_spec(MessageType::AgentMotion)->id_for(64), other));
}

TEST(Crc8, EmptyInputAndOtherKnownValues) {
  // Empty message: init XOR final = 0x00.
  EXPECT_EQ(crc8_sae_j1850(nullptr, 0), 0x00);
  // AUTOSAR SWS_Crc example values for Crc_CalculateCRC8.
  const std::uint8_t zeros[4] = {0, 0, 0, 0};
  EXPECT_EQ(crc8_sae_j1850(zeros, 4), 0x59);
  const std::uint8_t mixed[3] = {0xF2, 0x01, 0x83};
  EXPECT_EQ(crc8_sae_j1850(mixed, 3), 0x37);
  const std::uint8_t ones[4] = {0xFF, 0xFF, 0xFF, 0xFF};
  EXPECT_EQ(crc8_sae_j1850(ones, 4), 0x74);
  const std::uint8_t other[4] = {0x0F, 0xAA, 0x00, 0x55};
  EXPECT_EQ(crc8_sae_j1850(other, 4), 0x79);
}

TEST(Crc8, MatchesReferenceOnManyInputs) {
  std::uint32_t x = 12345;
  for (int n = 0; n < 2000; ++n) {
    std::vector<std::uint8_t> v(static_cast<std::size_t>(n % 17));
    for (auto& b : v) {
      x = x * 1664525u + 1013904223u;
      b = static_cast<std::uint8_t>(x >> 24);
    }
    ASSERT_EQ(crc8_sae_j1850(v.data(), v.size()), test::reference_crc8(v)) << n;
  }
}

TEST(Crc8, FrameCrcCoversIdentifierLittleEndianThenBytes1To7) {
  std::array<std::uint8_t, kMaxDlc> d = {0xAA, 1, 2, 3, 4, 5, 6, 7};
  const std::uint32_t id = 0x0C800001;
  const std::uint8_t expect = test::reference_crc8({0x01, 0x00, 0x80, 0x0C, 1, 2, 3, 4, 5, 6, 7});
  EXPECT_EQ(frame_crc(id, d), expect);
  d[0] = 0x55;  // byte 0 (the CRC itself) is not covered
  EXPECT_EQ(frame_crc(id, d), expect);
}

TEST(Identifier, FieldPositions) {
  EXPECT_EQ(make_id(0, MessageType::Sync, 0), 0x00040000u);
  EXPECT_EQ(make_id(3, MessageType::AgentPose, 1), (3u << 26) | (0x20u << 18) | 1u);
  EXPECT_EQ(make_id(7, static_cast<MessageType>(0xFF), 127), 0x1FFC007Fu);
  EXPECT_EQ(kPriorityMask | kTypeMask | kReservedMask | kNodeIdMask, kExtendedIdMask);
  EXPECT_EQ(kPriorityMask & kTypeMask, 0u);
  EXPECT_EQ(kTypeMask & kReservedMask, 0u);
  EXPECT_EQ(kReservedMask & kNodeIdMask, 0u);
  EXPECT_EQ(kMaxNodeId, 127);
  EXPECT_EQ(kMasterNodeId, 0);
}

TEST(Identifier, MakeIdMasksOutOfFieldValues) {
  // Priority and sender are truncated to their fields, never spilling into neighbours.
  EXPECT_EQ(make_id(8, MessageType::Heartbeat, 0), make_id(0, MessageType::Heartbeat, 0));
  EXPECT_EQ(make_id(4, MessageType::Heartbeat, 0x80), make_id(4, MessageType::Heartbeat, 0));
  EXPECT_EQ(make_id(4, MessageType::Heartbeat, 0xFF), make_id(4, MessageType::Heartbeat, 0x7F));
}

TEST(Identifier, AccessorsInvertMakeIdForEveryField) {
  for (std::uint8_t prio = 0; prio < 8; ++prio) {
    for (unsigned type = 0; type < 256; type += 17) {
      for (unsigned node = 0; node < 128; node += 9) {
        const auto id = make_id(prio, static_cast<MessageType>(type), static_cast<NodeId>(node));
        ASSERT_EQ(priority_of(id), prio);
        ASSERT_EQ(type_code_of(id), type);
        ASSERT_EQ(sender_of(id), node);
        ASSERT_TRUE(reserved_bits_clear(id));
        ASSERT_EQ(id & ~kExtendedIdMask, 0u);
      }
    }
  }
}

TEST(Identifier, ReservedBitsDetected) {
  const auto id = make_id(3, MessageType::AgentPose, 5);
  for (unsigned b = 7; b <= 17; ++b) EXPECT_FALSE(reserved_bits_clear(id | (1u << b))) << b;
  for (unsigned b : {0u, 6u, 18u, 25u, 26u, 28u})
    EXPECT_TRUE(reserved_bits_clear(id ^ (1u << b))) << b;
}

TEST(Identifier, MaskingStripsOnlyTheSender) {
  for (const MessageSpec& m : kMessages) {
    for (unsigned node = 0; node <= kMaxNodeId; ++node) {
      const auto id = m.id_for(static_cast<NodeId>(node));
      ASSERT_EQ(id & ~kNodeIdMask, m.id_for(0));
      ASSERT_EQ(sender_of(id), node);
      ASSERT_EQ(find_spec_by_id(id), &m);
    }
  }
}

TEST(Identifier, PrioritiesOrderSyncReshapeReportsStateHeartbeat) {
  auto prio = [](MessageType t) { return find_spec(t)->priority; };
  EXPECT_LT(prio(MessageType::Sync), prio(MessageType::ReshapeCommand));
  EXPECT_LT(prio(MessageType::ReshapeCommand), prio(MessageType::ObstacleReport));
  EXPECT_EQ(prio(MessageType::ObstacleReport), prio(MessageType::GapReport));
  EXPECT_EQ(prio(MessageType::ObstacleReport), prio(MessageType::SlotAssignment));
  EXPECT_LT(prio(MessageType::GapReport), prio(MessageType::AgentPose));
  EXPECT_EQ(prio(MessageType::AgentPose), prio(MessageType::AgentMotion));
  EXPECT_LT(prio(MessageType::AgentMotion), prio(MessageType::Heartbeat));
  // Arbitration: the numerically smaller identifier wins, whatever the senders.
  EXPECT_LT(find_spec(MessageType::Sync)->id_for(kMaxNodeId),
            find_spec(MessageType::ReshapeCommand)->id_for(1));
  EXPECT_LT(find_spec(MessageType::SlotAssignment)->id_for(kMaxNodeId),
            find_spec(MessageType::AgentPose)->id_for(0));
  EXPECT_LT(find_spec(MessageType::AgentMotion)->id_for(kMaxNodeId),
            find_spec(MessageType::Heartbeat)->id_for(0));
  // Within one message type the lower node ID wins.
  EXPECT_LT(find_spec(MessageType::AgentPose)->id_for(1),
            find_spec(MessageType::AgentPose)->id_for(2));
}

TEST(Identifier, FindSpec) {
  for (const MessageSpec& m : kMessages) EXPECT_EQ(find_spec(m.type), &m);
  EXPECT_EQ(find_spec(static_cast<MessageType>(0x00)), nullptr);
  EXPECT_EQ(find_spec(static_cast<MessageType>(0xFF)), nullptr);
  EXPECT_EQ(find_spec_by_id(0), nullptr);
  // Right type, wrong priority.
  EXPECT_EQ(find_spec_by_id(make_id(0, MessageType::Heartbeat, 1)), nullptr);
}

// The receive path's one-lookup identification against the walk over the message set, on
// every type code, priority and sender, with each reserved bit and each bit above the 29 set.
TEST(Identifier, SpecOfIdFindsWhatTheWalkFinds) {
  std::vector<std::uint32_t> extra = {0};
  for (unsigned b = kReservedShift; b < 18; ++b) extra.push_back(1u << b);
  for (unsigned b = 29; b < 32; ++b) extra.push_back(1u << b);
  std::size_t found = 0;
  for (std::uint32_t code = 0; code < 256; ++code) {
    for (std::uint32_t priority = 0; priority < 8; ++priority) {
      for (std::uint32_t node : {0u, 1u, 64u, 127u}) {
        for (std::uint32_t x : extra) {
          const std::uint32_t id = (priority << kPriorityShift) | (code << kTypeShift) | node | x;
          ASSERT_EQ(spec_of_id(id), find_spec_by_id(id)) << std::hex << id;
          if (spec_of_id(id) != nullptr) ++found;
        }
      }
    }
  }
  EXPECT_EQ(found, 4u * kMessageCount);  // each message at its priority, reserved bits clear
}

TEST(BusTiming, ClosedFormsOfDavisEtAl) {
  for (std::uint8_t s = 0; s <= 8; ++s) {
    EXPECT_EQ(worst_case_frame_bits(false, s), 55u + 10u * s) << int{s};
    EXPECT_EQ(worst_case_frame_bits(true, s), 80u + 10u * s) << int{s};
    EXPECT_EQ(unstuffed_frame_bits(false, s), 47u + 8u * s) << int{s};
    EXPECT_EQ(unstuffed_frame_bits(true, s), 67u + 8u * s) << int{s};
  }
  EXPECT_EQ(worst_case_frame_bits(true, kDlc), 160u);
}

TEST(Status, NamesAreUniqueAndStable) {
  std::set<std::string> names;
  for (std::uint8_t i = 0; i < kStatusCount; ++i) {
    const std::string n = to_string(static_cast<Status>(i));
    EXPECT_NE(n, "?");
    EXPECT_TRUE(names.insert(n).second) << n;
  }
  EXPECT_STREQ(to_string(Status::Ok), "ok");
  EXPECT_STREQ(to_string(Status::BadCrc), "bad_crc");
  EXPECT_STREQ(to_string(static_cast<Status>(kStatusCount)), "?");
}

}  // namespace
}  // namespace swarm::can
