// The message table itself (message_set.hpp): layout consistency that the codec, the DBC
// and the documentation all rely on.
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <set>
#include <string>

#include "can_protocol/message_set.hpp"
#include "can_protocol/messages.hpp"
#include "can_protocol/secured_frame.hpp"

namespace swarm::can {
namespace {

std::uint64_t bits_of(const SignalSpec& s) {
  const std::uint64_t mask =
      s.length >= 64 ? ~std::uint64_t{0} : ((std::uint64_t{1} << s.length) - 1u);
  return mask << s.start_bit;
}

TEST(MessageTable, NotEmptyAndCountMatches) {
  EXPECT_EQ(kMessageCount, sizeof(kMessages) / sizeof(kMessages[0]));
  EXPECT_EQ(kMessageCount, 8u);
}

TEST(MessageTable, UniqueTypeCodesNamesAndIdentifiers) {
  std::set<unsigned> codes;
  std::set<std::string> names;
  std::set<std::uint32_t> ids;
  for (const MessageSpec& m : kMessages) {
    EXPECT_TRUE(codes.insert(static_cast<unsigned>(m.type)).second) << m.name;
    EXPECT_TRUE(names.insert(m.name).second) << m.name;
    EXPECT_TRUE(ids.insert(m.id_for(0)).second) << m.name;
    EXPECT_LE(m.priority, 7) << m.name;
    EXPECT_NE(std::strlen(m.name), 0u);
    EXPECT_NE(std::strlen(m.comment), 0u) << m.name;
    const std::string sender = m.sender;
    EXPECT_TRUE(sender == "master" || sender == "leader" || sender == "agent") << m.name;
  }
}

TEST(MessageTable, EverySpecStartsWithCrcAndCounter) {
  for (const MessageSpec& m : kMessages) {
    ASSERT_GE(m.signal_count, 3) << m.name;
    const SignalSpec& crc = m.signals[kCrcSignal];
    const SignalSpec& ctr = m.signals[kCounterSignal];
    EXPECT_STREQ(crc.name, "Crc") << m.name;
    EXPECT_EQ(crc.start_bit, 0) << m.name;
    EXPECT_EQ(crc.length, 8) << m.name;
    EXPECT_FALSE(crc.is_signed);
    EXPECT_EQ(crc.raw_min(), 0);
    EXPECT_EQ(crc.raw_max(), 255);
    EXPECT_STREQ(ctr.name, "Counter") << m.name;
    EXPECT_EQ(ctr.start_bit, 8) << m.name;
    EXPECT_EQ(ctr.length, 4) << m.name;
    EXPECT_FALSE(ctr.is_signed);
    EXPECT_EQ(ctr.raw_min(), 0);
    EXPECT_EQ(ctr.raw_max(), 15);
  }
}

TEST(MessageTable, AtMostMaxSignalsAndPayloadStartsAtBit12) {
  for (const MessageSpec& m : kMessages) {
    EXPECT_LE(m.signal_count, kMaxSignals) << m.name;
    unsigned lowest = 64;
    for (std::uint8_t i = 2; i < m.signal_count; ++i) {
      lowest = std::min<unsigned>(lowest, m.signals[i].start_bit);
    }
    EXPECT_EQ(lowest, kPayloadStartBit) << m.name;
  }
}

TEST(MessageTable, SignalsWithin64BitsAndNotOverlapping) {
  for (const MessageSpec& m : kMessages) {
    std::uint64_t used = 0;
    for (std::uint8_t i = 0; i < m.signal_count; ++i) {
      const SignalSpec& s = m.signals[i];
      ASSERT_GE(s.length, 1) << m.name << "." << s.name;
      ASSERT_LE(s.start_bit + s.length, 64) << m.name << "." << s.name;
      EXPECT_EQ(used & bits_of(s), 0u) << m.name << "." << s.name << " overlaps";
      used |= bits_of(s);
    }
  }
}

TEST(MessageTable, SignalNamesUniqueWithinMessage) {
  for (const MessageSpec& m : kMessages) {
    std::set<std::string> names;
    for (std::uint8_t i = 0; i < m.signal_count; ++i) {
      const std::string n = m.signals[i].name;
      EXPECT_TRUE(names.insert(n).second) << m.name << "." << n;
      // DBC identifiers: C-like names.
      for (char c : n) EXPECT_TRUE(std::isalnum(static_cast<unsigned char>(c)) || c == '_') << n;
    }
  }
}

TEST(MessageTable, RawRangeFitsBitLengthAndSignedness) {
  for (const MessageSpec& m : kMessages) {
    for (std::uint8_t i = 0; i < m.signal_count; ++i) {
      const SignalSpec& s = m.signals[i];
      SCOPED_TRACE(std::string(m.name) + "." + s.name);
      ASSERT_LT(s.length, 63);
      const std::int64_t lo = s.is_signed ? -(std::int64_t{1} << (s.length - 1)) : 0;
      const std::int64_t hi =
          s.is_signed ? (std::int64_t{1} << (s.length - 1)) - 1 : (std::int64_t{1} << s.length) - 1;
      EXPECT_LE(s.raw_min(), s.raw_max());
      EXPECT_GE(s.raw_min(), lo);
      EXPECT_LE(s.raw_max(), hi);
      EXPECT_GT(s.scale, 0.0);
      EXPECT_LT(s.minimum, s.maximum);
      // The stated physical range lies on the raw grid: the limits are exact wire values.
      EXPECT_NEAR((s.minimum - s.offset) / s.scale, static_cast<double>(s.raw_min()), 1e-6);
      EXPECT_NEAR((s.maximum - s.offset) / s.scale, static_cast<double>(s.raw_max()), 1e-6);
      // Cached float views equal the double values rounded once.
      EXPECT_EQ(s.scale_f(), static_cast<float>(s.scale));
      EXPECT_EQ(s.offset_f(), static_cast<float>(s.offset));
      EXPECT_EQ(s.min_f(), static_cast<float>(s.minimum));
      EXPECT_EQ(s.max_f(), static_cast<float>(s.maximum));
      if (s.wraps) {
        // A wrapping angle uses the whole raw field: [min, min + span) with span = 2^len * scale.
        EXPECT_TRUE(s.is_signed);
        EXPECT_EQ(s.raw_min(), lo);
        EXPECT_EQ(s.raw_max(), hi);
        EXPECT_DOUBLE_EQ(std::ldexp(s.scale, s.length), 360.0);
      }
    }
  }
}

TEST(MessageTable, ValueTablesCompleteAndInRange) {
  for (const MessageSpec& m : kMessages) {
    for (std::uint8_t i = 0; i < m.signal_count; ++i) {
      const SignalSpec& s = m.signals[i];
      SCOPED_TRACE(std::string(m.name) + "." + s.name);
      if (s.values == nullptr) {
        EXPECT_EQ(s.value_count, 0);
        continue;
      }
      EXPECT_EQ(s.scale, 1.0);
      EXPECT_EQ(s.offset, 0.0);
      // Enumerations name every value their range admits, in order.
      ASSERT_EQ(s.raw_min(), 0);
      ASSERT_EQ(static_cast<std::int64_t>(s.value_count), s.raw_max() + 1);
      std::set<std::string> names;
      for (std::uint8_t k = 0; k < s.value_count; ++k) {
        EXPECT_EQ(s.values[k].value, k);
        EXPECT_TRUE(names.insert(s.values[k].name).second) << s.values[k].name;
      }
    }
  }
}

TEST(MessageTable, EnumsMatchTheirValueTables) {
  EXPECT_STREQ(kModeNames[static_cast<int>(Mode::Failsafe)].name, "failsafe");
  EXPECT_STREQ(kModeNames[static_cast<int>(Mode::TurnBack)].name, "turn_back");
  EXPECT_STREQ(kRoleNames[static_cast<int>(Role::TemporaryLeader)].name, "temporary_leader");
  EXPECT_STREQ(kCaseNames[static_cast<int>(ReshapeCase::NarrowGap)].name, "narrow_gap");
  EXPECT_STREQ(kMergeNames[static_cast<int>(Merge::RightIntoLeft)].name, "right_into_left");
  EXPECT_STREQ(kPhaseNames[static_cast<int>(Phase::TurnBack)].name, "turn_back");
}

TEST(MessageTable, PeriodsAndSenders) {
  for (const MessageSpec& m : kMessages) {
    if (m.period_ms != 0) {
      EXPECT_EQ(1000 % m.period_ms, 0) << m.name << ": whole Hz rates";
    }
  }
  EXPECT_EQ(find_spec(MessageType::Sync)->period_ms, 0);  // follows the step, not a fixed rate
  EXPECT_STREQ(find_spec(MessageType::Sync)->sender, "master");
  EXPECT_EQ(find_spec(MessageType::AgentPose)->period_ms, 100);
  EXPECT_EQ(find_spec(MessageType::AgentMotion)->period_ms, 100);
  EXPECT_EQ(find_spec(MessageType::Heartbeat)->period_ms, 1000);
  EXPECT_EQ(find_spec(MessageType::SlotAssignment)->period_ms, 0);
}

// The typed structs expose each payload signal: spot-check the field <-> signal mapping.
TEST(MessageTable, MessageIdMatchesMakeId) {
  for (const MessageSpec& m : kMessages) {
    EXPECT_EQ(m.id_for(42), make_id(m.priority, m.type, 42));
    EXPECT_EQ(type_code_of(m.id_for(42)), static_cast<unsigned>(m.type));
    EXPECT_EQ(priority_of(m.id_for(42)), m.priority);
  }
}

}  // namespace
}  // namespace swarm::can

namespace swarm::can {
namespace {

// Issue 12: every message that can change another agent's behaviour carries a MAC. Only the
// simulator's lockstep Sync (node 0) is E2E-only; a message added later (the election claim)
// fails here unless it is secured.
TEST(MessageTable, EveryMessageButSyncIsSecured) {
  for (const MessageSpec& m : kMessages) {
    EXPECT_EQ(m.secured(), m.type != MessageType::Sync) << m.name;
    EXPECT_EQ(m.frame_bytes(), m.secured() ? kSecuredFrameBytes : kDlc) << m.name;
  }
}

// The secured layout fits: the 8-byte block, then freshness and MAC without overlap, filling
// the 12 bytes of CAN FD DLC 9 exactly (ISO 11898-1: DLC 9 = 12 bytes).
TEST(MessageTable, SecuredLayoutFillsACanFdFrameOfDlc9) {
  constexpr std::uint8_t kFdLengths[16] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64};
  EXPECT_EQ(kFdLengths[kSecuredFdDlc], kSecuredFrameBytes);
  EXPECT_EQ(kFreshnessSignalSpec.start_bit, 64);
  EXPECT_EQ(kFreshnessSignalSpec.length, kTruncatedFreshnessBits);
  EXPECT_EQ(kMacSignalSpec.start_bit, kFreshnessSignalSpec.start_bit + kFreshnessSignalSpec.length);
  EXPECT_EQ(kMacSignalSpec.start_bit + kMacSignalSpec.length, 8 * kSecuredFrameBytes);
  EXPECT_EQ(kSecuredMacBytes * 8, kMacSignalSpec.length);
  EXPECT_EQ(kSecuredFreshnessByte, 8);
  EXPECT_EQ(kSecuredMacByte, 9);
  for (const MessageSpec& m : kMessages) {
    for (std::uint8_t i = 0; i < m.signal_count; ++i) {
      EXPECT_LE(m.signals[i].start_bit + m.signals[i].length, 64) << m.name << " " << i;
    }
  }
}

}  // namespace
}  // namespace swarm::can
