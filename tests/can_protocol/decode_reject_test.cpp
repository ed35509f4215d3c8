// Frames the decoder must refuse, each with its Status; single-bit corruption anywhere in
// the identifier or data; raw values outside their range behind a valid CRC; random junk.
#include <gtest/gtest.h>

#include <random>
#include <string>

#include "can_protocol/messages.hpp"
#include "can_protocol/signal_codec.hpp"
#include "test_util.hpp"

namespace swarm::can {
namespace {

// A valid frame of each message type, from `sender`.
std::vector<Frame> one_of_each(NodeId sender) {
  std::vector<Frame> v;
  Frame f;
  auto add = [&](Status st) {
    EXPECT_EQ(st, Status::Ok);
    v.push_back(f);
  };
  add(encode(Sync{77, 20}, sender, 1, f));
  add(encode(ReshapeCommand{9, ReshapeCase::Gap, Merge::LeftIntoRight, Phase::Reshape, 3.0f, 12.0f},
             sender, 2, f));
  add(encode(ObstacleReport{2, 40.0f, -20.0f, 25.0f, 2.5f}, sender, 3, f));
  add(encode(GapReport{100.0f, -200.0f, 8.0f}, sender, 4, f));
  add(encode(SlotAssignment{1, 4, 3, 5}, sender, 5, f));
  add(encode(AgentPose{10.0f, 20.0f, 30.0f}, sender, 6, f));
  add(encode(AgentMotion{1.0f, -1.0f, Mode::Formation, Role::Leader, 0, 1}, sender, 7, f));
  add(encode(Heartbeat{60, 0, Mode::Formation, 0}, sender, 8, f));
  EXPECT_EQ(v.size(), kMessageCount);
  return v;
}

Status decode_status(const Frame& f) {
  Message m;
  m.type = MessageType::Sync;
  m.sender = 99;
  const Status st = decode(f, m);
  if (st != Status::Ok) {
    // Output untouched on failure.
    EXPECT_EQ(m.type, MessageType::Sync);
    EXPECT_EQ(m.sender, 99);
  }
  return st;
}

TEST(DecodeReject, ValidFramesAccepted) {
  for (NodeId node : {NodeId{0}, NodeId{1}, NodeId{64}, NodeId{127}}) {
    for (const Frame& f : one_of_each(node)) EXPECT_EQ(decode_status(f), Status::Ok);
  }
}

TEST(DecodeReject, NotExtended) {
  for (Frame f : one_of_each(1)) {
    f.extended = false;
    EXPECT_EQ(decode_status(f), Status::NotExtended);
    f.id &= 0x7FF;
    EXPECT_EQ(decode_status(f), Status::NotExtended);
  }
}

TEST(DecodeReject, WrongDlc) {
  for (Frame f : one_of_each(1)) {
    for (unsigned dlc : {0u, 1u, 2u, 3u, 4u, 5u, 6u, 7u, 9u, 10u, 12u, 15u, 16u, 64u, 255u}) {
      f.dlc = static_cast<std::uint8_t>(dlc);
      EXPECT_EQ(decode_status(f), Status::WrongDlc) << dlc;
    }
  }
}

TEST(DecodeReject, UnknownTypeCodes) {
  for (unsigned code = 0; code < 256; ++code) {
    const bool known = find_spec(static_cast<MessageType>(code)) != nullptr;
    for (std::uint8_t prio = 0; prio < 8; ++prio) {
      const std::uint32_t id = make_id(prio, static_cast<MessageType>(code), 1);
      const Frame f = test::forge(id, 0);
      const MessageSpec* spec = find_spec(static_cast<MessageType>(code));
      if (known && spec->priority == prio) continue;
      ASSERT_EQ(decode_status(f), Status::UnknownId) << code << " prio " << int{prio};
    }
  }
}

TEST(DecodeReject, WrongPriorityForKnownType) {
  for (const MessageSpec& m : kMessages) {
    for (std::uint8_t prio = 0; prio < 8; ++prio) {
      const Frame f = test::forge(make_id(prio, m.type, 5), test::minimal_word(m));
      EXPECT_EQ(decode_status(f), prio == m.priority ? Status::Ok : Status::UnknownId)
          << m.name << " prio " << int{prio};
    }
  }
}

TEST(DecodeReject, IdentifierBeyond29Bits) {
  for (const Frame& good : one_of_each(3)) {
    for (unsigned b = 29; b < 32; ++b) {
      Frame f = test::forge(good.id | (1u << b), test::word_of(good));
      EXPECT_EQ(decode_status(f), Status::UnknownId) << b;
    }
  }
}

TEST(DecodeReject, ReservedBitsEvenWithValidCrc) {
  for (const Frame& good : one_of_each(3)) {
    for (unsigned b = 7; b <= 17; ++b) {
      const Frame f = test::forge(good.id | (1u << b), test::word_of(good));
      EXPECT_EQ(decode_status(f), Status::ReservedBits) << b;
    }
    const Frame all = test::forge(good.id | kReservedMask, test::word_of(good));
    EXPECT_EQ(decode_status(all), Status::ReservedBits);
  }
}

// The status a single flipped identifier bit must produce, from the layout alone.
Status expected_for_id(std::uint32_t id) {
  if ((id & ~kExtendedIdMask) != 0) return Status::UnknownId;
  if ((id & kReservedMask) != 0) return Status::ReservedBits;
  if (find_spec_by_id(id) == nullptr) return Status::UnknownId;
  return Status::BadCrc;  // another valid identifier (node ID, or a sibling type): the CRC covers
                          // it
}

TEST(DecodeReject, EverySingleBitFlipIsRejected) {
  int bad_crc_by_id = 0;
  for (NodeId node : {NodeId{0}, NodeId{1}, NodeId{42}, NodeId{127}}) {
    for (const Frame& good : one_of_each(node)) {
      SCOPED_TRACE(find_spec_by_id(good.id)->name);
      for (unsigned b = 0; b < 64; ++b) {
        Frame f = good;
        f.data[b / 8] = static_cast<std::uint8_t>(f.data[b / 8] ^ (1u << (b % 8)));
        ASSERT_EQ(decode_status(f), Status::BadCrc) << "data bit " << b;
      }
      for (unsigned b = 0; b < 32; ++b) {
        Frame f = good;
        f.id ^= 1u << b;
        const Status expect = expected_for_id(f.id);
        ASSERT_EQ(decode_status(f), expect) << "id bit " << b;
        if (b < kNodeIdBits) {
          ASSERT_EQ(expect, Status::BadCrc) << "node bits are CRC-protected";
        }
        if (expect == Status::BadCrc) ++bad_crc_by_id;
      }
      Frame f = good;
      f.extended = false;
      ASSERT_EQ(decode_status(f), Status::NotExtended);
    }
  }
  // Node bits, and at least AgentPose <-> AgentMotion and ObstacleReport <-> SlotAssignment.
  EXPECT_GT(bad_crc_by_id, static_cast<int>(4 * kMessageCount * kNodeIdBits));
}

TEST(DecodeReject, EveryWrongCrcValue) {
  for (const Frame& good : one_of_each(9)) {
    for (unsigned c = 0; c < 256; ++c) {
      Frame f = good;
      f.data[0] = static_cast<std::uint8_t>(c);
      ASSERT_EQ(decode_status(f), c == good.data[0] ? Status::Ok : Status::BadCrc) << c;
    }
  }
}

TEST(DecodeReject, FrameFromAnotherIdentifierIsBadCrc) {
  // Same payload re-sent under a sibling identifier (same layout family): CRC catches it.
  const auto frames = one_of_each(5);
  Frame f = frames[5];  // AgentPose
  f.id = find_spec(MessageType::AgentPose)->id_for(6);
  EXPECT_EQ(decode_status(f), Status::BadCrc);
  f = frames[5];
  f.id = find_spec(MessageType::AgentMotion)->id_for(5);
  EXPECT_EQ(decode_status(f), Status::BadCrc);
}

TEST(DecodeReject, ChecksRunInDocumentedOrder) {
  // not extended > identifier > reserved > unknown > DLC > CRC > range
  Frame f = test::forge(make_id(0, static_cast<MessageType>(0x77), 1) | (1u << 9), 0);
  f.dlc = 3;
  f.data[0] ^= 1;
  f.extended = false;
  EXPECT_EQ(decode_status(f), Status::NotExtended);
  f.extended = true;
  EXPECT_EQ(decode_status(f), Status::ReservedBits);
  f.id &= ~kReservedMask;
  EXPECT_EQ(decode_status(f), Status::UnknownId);
  const MessageSpec& hb = *find_spec(MessageType::Heartbeat);
  std::uint64_t w = test::put(0, hb.signals[4], 9);  // Mode = 9
  f = test::forge(hb.id_for(1), w);
  f.dlc = 7;
  f.data[0] ^= 1;
  EXPECT_EQ(decode_status(f), Status::WrongDlc);
  f.dlc = 8;
  EXPECT_EQ(decode_status(f), Status::BadCrc);
  f.data[0] ^= 1;
  EXPECT_EQ(decode_status(f), Status::OutOfRange);
}

TEST(DecodeReject, ModeNineWithValidCrcIsOutOfRange) {
  const MessageSpec& motion = *find_spec(MessageType::AgentMotion);
  const SignalSpec& mode = motion.signals[4];
  ASSERT_STREQ(mode.name, "Mode");
  const std::uint64_t base = test::minimal_word(motion);
  EXPECT_EQ(decode_status(test::forge(motion.id_for(1), test::put(base, mode, 7))), Status::Ok);
  EXPECT_EQ(decode_status(test::forge(motion.id_for(1), test::put(base, mode, 9))),
            Status::OutOfRange);
}

// Every raw value a field can hold but its range excludes, behind a valid CRC.
TEST(DecodeReject, RawValuesOutsideRangeWithValidCrc) {
  int checked = 0;
  for (const MessageSpec& m : kMessages) {
    const std::uint64_t base = test::minimal_word(m);
    ASSERT_EQ(decode_status(test::forge(m.id_for(1), base)), Status::Ok) << m.name;
    for (std::uint8_t i = 2; i < m.signal_count; ++i) {
      const SignalSpec& s = m.signals[i];
      SCOPED_TRACE(std::string(m.name) + "." + s.name);
      const std::int64_t lo = s.is_signed ? -(std::int64_t{1} << (s.length - 1)) : 0;
      const std::int64_t hi =
          s.is_signed ? (std::int64_t{1} << (s.length - 1)) - 1 : (std::int64_t{1} << s.length) - 1;
      for (std::int64_t raw :
           {lo, s.raw_min() - 1, s.raw_min(), s.raw_max(), s.raw_max() + 1, hi}) {
        if (raw < lo || raw > hi) continue;
        const bool ok = raw >= s.raw_min() && raw <= s.raw_max();
        const Frame f = test::forge(m.id_for(1), test::put(base, s, raw));
        EXPECT_EQ(decode_status(f), ok ? Status::Ok : Status::OutOfRange) << raw;
        if (!ok) ++checked;
      }
    }
  }
  // StepMs, Merge, Agent, Slot, AgentCount, Left/Right/ObsAng, Mode x2, Role...
  EXPECT_GE(checked, 12);
}

TEST(DecodeReject, UnusedPayloadBitsAreIgnoredButCrcProtected) {
  // Sync uses bits 0..51: bits 52..63 are padding, sent as 0, not interpreted.
  const MessageSpec& sync = *find_spec(MessageType::Sync);
  const std::uint64_t w = test::minimal_word(sync) | (std::uint64_t{0xFFF} << 52);
  EXPECT_EQ(decode_status(test::forge(sync.id_for(0), w)), Status::Ok);
}

TEST(DecodeReject, UnpackReportsNoSpecOnFailure) {
  Frame f = one_of_each(1)[0];
  f.data[3] ^= 0x10;
  const MessageSpec* spec = &kMessages[0];
  RawSignals raw{};
  raw[2] = 1234;
  EXPECT_EQ(unpack(f, spec, raw), Status::BadCrc);
  EXPECT_EQ(spec, nullptr);
  EXPECT_EQ(raw[2], 1234) << "raw values untouched on failure";
}

// Random frames (the malformed-input path runs under ASan/UBSan in CI): never Ok unless the
// CRC is right, and an accepted frame decodes to in-range values only.
TEST(DecodeReject, RandomFramesNeverCrashAndRarelyPass) {
  std::mt19937_64 rng(0xC0FFEE);
  int ok = 0;
  for (int n = 0; n < 200000; ++n) {
    Frame f;
    const std::uint64_t r = rng();
    const MessageSpec& m = kMessages[r % kMessageCount];
    // Mostly plausible identifiers so the deeper checks are reached.
    switch ((r >> 8) % 4) {
      case 0:
        f.id = static_cast<std::uint32_t>(rng());
        break;
      case 1:
        f.id = static_cast<std::uint32_t>(rng()) & kExtendedIdMask;
        break;
      default:
        f.id = m.id_for(static_cast<NodeId>((r >> 16) % 128));
        break;
    }
    f.extended = ((r >> 24) % 16) != 0;
    f.dlc = ((r >> 28) % 4) == 0 ? static_cast<std::uint8_t>(rng()) : 8;
    const std::uint64_t w = rng();
    for (std::size_t i = 0; i < 8; ++i) f.data[i] = static_cast<std::uint8_t>(w >> (8 * i));
    if (((r >> 32) % 2) == 0) f.data[0] = frame_crc(f.id & kExtendedIdMask, f.data);
    Message out;
    const Status st = decode(f, out);
    if (st == Status::Ok) {
      ++ok;
      ASSERT_EQ(f.data[0], frame_crc(f.id, f.data));
      ASSERT_TRUE(f.extended);
      ASSERT_EQ(f.dlc, 8);
      const MessageSpec* spec = nullptr;
      RawSignals raw{};
      ASSERT_EQ(unpack(f, spec, raw), Status::Ok);
      for (std::uint8_t i = 0; i < spec->signal_count; ++i) {
        ASSERT_GE(raw[i], spec->signals[i].raw_min());
        ASSERT_LE(raw[i], spec->signals[i].raw_max());
      }
    } else {
      ASSERT_LT(static_cast<unsigned>(st), kStatusCount);
    }
  }
  EXPECT_GT(ok, 1000);
}

}  // namespace
}  // namespace swarm::can
