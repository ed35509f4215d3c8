// Encode/decode round trips of every message type, and the table-driven codec
// (to_raw / to_physical / pack / unpack) on its own.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "can_protocol/messages.hpp"
#include "can_protocol/signal_codec.hpp"
#include "test_util.hpp"

namespace swarm::can {
namespace {

constexpr float kAngle = static_cast<float>(kAngleLsb);

// Decodes `f`, expecting success and the given type, sender and counter.
Message decoded(const Frame& f, MessageType type, NodeId sender, std::uint8_t counter) {
  Message m;
  EXPECT_EQ(decode(f, m), Status::Ok);
  EXPECT_EQ(m.type, type);
  EXPECT_EQ(m.sender, sender);
  EXPECT_EQ(m.counter, counter);
  return m;
}

template <typename T>
Frame encoded(const T& msg, NodeId sender, std::uint8_t counter) {
  Frame f;
  EXPECT_EQ(encode(msg, sender, counter, f), Status::Ok);
  EXPECT_TRUE(f.extended);
  EXPECT_EQ(f.dlc, 8);
  EXPECT_EQ(sender_of(f.id), sender);
  EXPECT_EQ(f.data[1] & 0x0F, counter & 0x0F);
  EXPECT_EQ(f.data[0], test::reference_crc8(test::protected_bytes(f.id, f)));
  return f;
}

TEST(RoundTrip, Sync) {
  const Sync in{123456789u, 20};
  const Frame f = encoded(in, kMasterNodeId, 7);
  EXPECT_EQ(f.id, find_spec(MessageType::Sync)->id_for(0));
  const Message m = decoded(f, MessageType::Sync, 0, 7);
  EXPECT_EQ(m.sync.tick, in.tick);
  EXPECT_EQ(m.sync.step_ms, in.step_ms);
  // Tick is bits 12..43 little-endian, StepMs bits 44..51.
  EXPECT_EQ((test::word_of(f) >> 12) & 0xFFFFFFFFu, 123456789u);
  EXPECT_EQ((test::word_of(f) >> 44) & 0xFFu, 20u);
}

TEST(RoundTrip, ReshapeCommand) {
  const ReshapeCommand in{200,   ReshapeCase::NarrowGap, Merge::RightIntoLeft, Phase::Queue, 2.5f,
                          -45.0f};
  const Message m = decoded(encoded(in, 3, 15), MessageType::ReshapeCommand, 3, 15);
  EXPECT_EQ(m.reshape.epoch, 200);
  EXPECT_EQ(m.reshape.reshape_case, ReshapeCase::NarrowGap);
  EXPECT_EQ(m.reshape.merge, Merge::RightIntoLeft);
  EXPECT_EQ(m.reshape.phase, Phase::Queue);
  EXPECT_FLOAT_EQ(m.reshape.spacing_m, 2.5f);
  EXPECT_FLOAT_EQ(m.reshape.heading_deg, -45.0f);
}

TEST(RoundTrip, ObstacleReport) {
  const ObstacleReport in{3, 12.35f, -30.5f, 42.1f, 5.8f};
  const Message m = decoded(encoded(in, 1, 0), MessageType::ObstacleReport, 1, 0);
  EXPECT_EQ(m.obstacle.count, 3);
  EXPECT_NEAR(m.obstacle.distance_m, 12.35f, 0.025f);
  EXPECT_NEAR(m.obstacle.left_edge_deg, -30.5f, 0.05f);
  EXPECT_NEAR(m.obstacle.right_edge_deg, 42.1f, 0.05f);
  EXPECT_NEAR(m.obstacle.obs_angle_deg, 5.8f, 0.05f);
}

TEST(RoundTrip, GapReport) {
  const GapReport in{-1234.56f, 4321.09f, 7.325f};
  const Message m = decoded(encoded(in, 2, 9), MessageType::GapReport, 2, 9);
  EXPECT_NEAR(m.gap.centre_x_m, -1234.56f, 0.005f);
  EXPECT_NEAR(m.gap.centre_y_m, 4321.09f, 0.005f);
  EXPECT_NEAR(m.gap.width_m, 7.325f, 0.0125f);
}

TEST(RoundTrip, SlotAssignment) {
  const SlotAssignment in{17, 42, 5, 64};
  const Message m = decoded(encoded(in, 1, 4), MessageType::SlotAssignment, 1, 4);
  EXPECT_EQ(m.slot.epoch, 17);
  EXPECT_EQ(m.slot.agent, 42);
  EXPECT_EQ(m.slot.slot, 5);
  EXPECT_EQ(m.slot.agent_count, 64);
}

TEST(RoundTrip, AgentPose) {
  const AgentPose in{12.34f, -56.78f, 90.0f};
  const Frame f = encoded(in, 127, 1);
  EXPECT_EQ(f.id, 0x0C80007Fu);
  const Message m = decoded(f, MessageType::AgentPose, 127, 1);
  EXPECT_NEAR(m.pose.x_m, 12.34f, 0.005f);
  EXPECT_NEAR(m.pose.y_m, -56.78f, 0.005f);
  EXPECT_FLOAT_EQ(m.pose.heading_deg, 90.0f);
}

TEST(RoundTrip, AgentMotion) {
  const AgentMotion in{-1.5f, 3.25f, Mode::Avoidance, Role::TemporaryLeader, 7, 12};
  const Message m = decoded(encoded(in, 8, 14), MessageType::AgentMotion, 8, 14);
  EXPECT_FLOAT_EQ(m.motion.vx_mps, -1.5f);
  EXPECT_FLOAT_EQ(m.motion.vy_mps, 3.25f);
  EXPECT_EQ(m.motion.mode, Mode::Avoidance);
  EXPECT_EQ(m.motion.role, Role::TemporaryLeader);
  EXPECT_EQ(m.motion.leader, 7);
  EXPECT_EQ(m.motion.slot, 12);
}

TEST(RoundTrip, Heartbeat) {
  const Heartbeat in{86400, kHealthLocalization | kHealthNeighbourLost, Mode::Failsafe, 255};
  const Message m = decoded(encoded(in, 64, 2), MessageType::Heartbeat, 64, 2);
  EXPECT_EQ(m.heartbeat.uptime_s, 86400u);
  EXPECT_EQ(m.heartbeat.health, kHealthLocalization | kHealthNeighbourLost);
  EXPECT_EQ(m.heartbeat.mode, Mode::Failsafe);
  EXPECT_EQ(m.heartbeat.rejected, 255);
}

TEST(RoundTrip, DefaultConstructedMessagesEncode) {
  Frame f;
  EXPECT_EQ(encode(Sync{}, 0, 0, f), Status::Ok);
  EXPECT_EQ(encode(ReshapeCommand{}, 1, 0, f), Status::Ok);
  EXPECT_EQ(encode(ObstacleReport{}, 1, 0, f), Status::Ok);
  EXPECT_EQ(encode(GapReport{}, 1, 0, f), Status::Ok);
  EXPECT_EQ(encode(SlotAssignment{}, 1, 0, f), Status::Ok);
  EXPECT_EQ(encode(AgentPose{}, 1, 0, f), Status::Ok);
  EXPECT_EQ(encode(AgentMotion{}, 1, 0, f), Status::Ok);
  EXPECT_EQ(encode(Heartbeat{}, 1, 0, f), Status::Ok);
}

TEST(RoundTrip, DecodeThenEncodeIsIdentity) {
  // A decoded message re-encodes to the very same frame (float paths are stable).
  const AgentPose pose{-5242.88f, 5242.87f, -180.0f};
  Frame f = encoded(pose, 5, 3);
  Message m = decoded(f, MessageType::AgentPose, 5, 3);
  Frame g;
  ASSERT_EQ(encode(m.pose, m.sender, m.counter, g), Status::Ok);
  EXPECT_EQ(f, g);
  const ObstacleReport obs{15, 204.75f, -180.0f, 180.0f, 0.1f};
  f = encoded(obs, 1, 3);
  m = decoded(f, MessageType::ObstacleReport, 1, 3);
  ASSERT_EQ(encode(m.obstacle, m.sender, m.counter, g), Status::Ok);
  EXPECT_EQ(f, g);
}

TEST(RoundTrip, CounterIsMaskedToFourBits) {
  Frame a;
  Frame b;
  ASSERT_EQ(encode(Heartbeat{}, 1, 0x13, a), Status::Ok);
  ASSERT_EQ(encode(Heartbeat{}, 1, 0x03, b), Status::Ok);
  EXPECT_EQ(a, b);
  Message m;
  ASSERT_EQ(decode(a, m), Status::Ok);
  EXPECT_EQ(m.counter, 3);
}

TEST(RoundTrip, EverySenderAndCounter) {
  for (unsigned node = 0; node <= kMaxNodeId; ++node) {
    for (std::uint8_t c = 0; c < 16; ++c) {
      Frame f;
      ASSERT_EQ(encode(AgentPose{1.0f, 2.0f, 3.0f}, static_cast<NodeId>(node), c, f), Status::Ok);
      Message m;
      ASSERT_EQ(decode(f, m), Status::Ok);
      ASSERT_EQ(m.sender, node);
      ASSERT_EQ(m.counter, c);
    }
  }
}

TEST(RoundTrip, SenderAbove127IsBadNodeId) {
  Frame f;
  Frame untouched;
  f = untouched;
  EXPECT_EQ(encode(AgentPose{}, 128, 0, f), Status::BadNodeId);
  EXPECT_EQ(encode(Heartbeat{}, 255, 0, f), Status::BadNodeId);
  EXPECT_EQ(f, untouched) << "output left alone on failure";
}

// --- the table-driven layer ------------------------------------------------------------------

// For every real-valued signal: every raw value maps to a physical value that maps back to
// the same raw value (exhaustive; all fields are at most 20 bits wide).
TEST(SignalCodec, RawToPhysicalToRawIsIdentityForEveryRawValue) {
  for (const MessageSpec& m : kMessages) {
    for (std::uint8_t i = 2; i < m.signal_count; ++i) {
      const SignalSpec& s = m.signals[i];
      if (s.scale == 1.0 && s.values == nullptr && s.length > 20) continue;  // Tick: integers only
      SCOPED_TRACE(std::string(m.name) + "." + s.name);
      for (std::int64_t raw = s.raw_min(); raw <= s.raw_max(); ++raw) {
        const float phys = to_physical(s, raw);
        std::int64_t back = -1;
        ASSERT_EQ(to_raw(s, phys, back), Status::Ok) << raw << " -> " << phys;
        ASSERT_EQ(back, raw) << phys;
      }
    }
  }
}

TEST(SignalCodec, ToPhysicalUsesScaleAndOffset) {
  const SignalSpec s{"T", 12, 8, false, false, 0.5, -10.0, -10.0, 117.5, "C", "test"};
  EXPECT_FLOAT_EQ(to_physical(s, 0), -10.0f);
  EXPECT_FLOAT_EQ(to_physical(s, 255), 117.5f);
  std::int64_t raw = 0;
  EXPECT_EQ(to_raw(s, 0.0f, raw), Status::Ok);
  EXPECT_EQ(raw, 20);
  EXPECT_EQ(to_raw(s, -10.25f, raw), Status::OutOfRange);
  EXPECT_EQ(raw, 20) << "untouched on failure";
}

TEST(SignalCodec, RawRangeIsTheLastWordForLimitsOffTheGrid) {
  // 0.15 / 0.1 is 1.4999999999999998 in double (raw_max 1) but 1.5f in float: the float
  // range check passes, the rounded raw value (2) does not.
  const SignalSpec s{"OffGrid", 12, 4, false, false, 0.1, 0, 0, 0.15, "", "test"};
  ASSERT_EQ(s.raw_max(), 1);
  std::int64_t raw = 0;
  EXPECT_EQ(to_raw(s, 0.1f, raw), Status::Ok);
  EXPECT_EQ(raw, 1);
  EXPECT_EQ(to_raw(s, 0.15f, raw), Status::OutOfRange);
}

TEST(SignalCodec, RoundsHalfAwayFromZero) {
  const SignalSpec& x = kPoseSignals[2];  // PosX, 0.01 m
  std::int64_t raw = 0;
  // 0.25 LSB and 0.75 LSB either side of zero.
  ASSERT_EQ(to_raw(x, 0.0025f, raw), Status::Ok);
  EXPECT_EQ(raw, 0);
  ASSERT_EQ(to_raw(x, 0.0075f, raw), Status::Ok);
  EXPECT_EQ(raw, 1);
  ASSERT_EQ(to_raw(x, -0.0075f, raw), Status::Ok);
  EXPECT_EQ(raw, -1);
  ASSERT_EQ(to_raw(x, -0.0025f, raw), Status::Ok);
  EXPECT_EQ(raw, 0);
  const SignalSpec& h = kPoseSignals[4];  // Heading, exact binary LSB: true ties
  ASSERT_EQ(to_raw(h, 1.5f * kAngle, raw), Status::Ok);
  EXPECT_EQ(raw, 2);
  ASSERT_EQ(to_raw(h, -1.5f * kAngle, raw), Status::Ok);
  EXPECT_EQ(raw, -2);
  ASSERT_EQ(to_raw(h, 0.5f * kAngle, raw), Status::Ok);
  EXPECT_EQ(raw, 1);
  ASSERT_EQ(to_raw(h, -0.5f * kAngle, raw), Status::Ok);
  EXPECT_EQ(raw, -1);
}

TEST(SignalCodec, PackUnpackRandomRawValues) {
  std::mt19937_64 rng(20240601);
  for (const MessageSpec& m : kMessages) {
    SCOPED_TRACE(m.name);
    for (int n = 0; n < 2000; ++n) {
      RawSignals raw{};
      raw[kCrcSignal] = 0x1234;  // ignored by pack
      for (std::uint8_t i = 2; i < m.signal_count; ++i) {
        const SignalSpec& s = m.signals[i];
        std::uniform_int_distribution<std::int64_t> d(s.raw_min(), s.raw_max());
        raw[i] = n == 0 ? s.raw_min() : n == 1 ? s.raw_max() : d(rng);
      }
      const auto node = static_cast<NodeId>(rng() % 128);
      const auto counter = static_cast<std::uint8_t>(rng() % 16);
      Frame f;
      ASSERT_EQ(pack(m, node, counter, raw, f), Status::Ok);
      const MessageSpec* spec = nullptr;
      RawSignals back{};
      ASSERT_EQ(unpack(f, spec, back), Status::Ok);
      ASSERT_EQ(spec, &m);
      EXPECT_EQ(back[kCrcSignal], f.data[0]);
      EXPECT_EQ(back[kCounterSignal], counter);
      for (std::uint8_t i = 2; i < m.signal_count; ++i)
        ASSERT_EQ(back[i], raw[i]) << m.signals[i].name;
      for (std::uint8_t i = m.signal_count; i < kMaxSignals; ++i) ASSERT_EQ(back[i], 0);
    }
  }
}

// The signals of a frame read bit by bit from the spec, in 64 bits, with nothing of the
// codec's layout table: the oracle of unpack() and decode(), which read them as constants
// (in 32 bits where the field fits).
struct Reference {
  Status status = Status::Ok;
  std::int64_t raw[kMaxSignals]{};
};

Reference reference_signals(const MessageSpec& m, std::uint64_t word) {
  Reference r;
  for (std::uint8_t i = 0; i < m.signal_count; ++i) {
    const SignalSpec& s = m.signals[i];
    std::uint64_t bits = 0;
    for (std::uint8_t b = 0; b < s.length; ++b) bits |= ((word >> (s.start_bit + b)) & 1u) << b;
    std::int64_t v = static_cast<std::int64_t>(bits);
    if (s.is_signed && s.length < 64 && ((bits >> (s.length - 1u)) & 1u) != 0)
      v -= static_cast<std::int64_t>(std::uint64_t{1} << s.length);
    if (v < s.raw_min() || v > s.raw_max()) r.status = Status::OutOfRange;
    r.raw[i] = v;
  }
  return r;
}

float reference_real(const MessageSpec& m, const Reference& r, std::uint8_t payload) {
  const SignalSpec& s = m.signals[2 + payload];
  return static_cast<float>(r.raw[2 + payload]) * s.scale_f() + s.offset_f();
}

// Random words (most with some signal out of range, the rest within) under a valid CRC:
// unpack's raw values and decode's typed message are the reference's, bit for bit.
TEST(SignalCodec, UnpackAndDecodeReadEverySignalAsTheSpecSays) {
  std::mt19937_64 rng(20261217);
  for (const MessageSpec& m : kMessages) {
    SCOPED_TRACE(m.name);
    int in_range = 0;
    for (int n = 0; n < 20000; ++n) {
      std::uint64_t word = rng();
      if (n % 2 == 0) {  // every payload signal within its range
        for (std::uint8_t i = 2; i < m.signal_count; ++i) {
          const SignalSpec& s = m.signals[i];
          std::uniform_int_distribution<std::int64_t> d(s.raw_min(), s.raw_max());
          word = test::put(word, s, n == 0 ? s.raw_min() : n == 2 ? s.raw_max() : d(rng));
        }
      }
      const auto node = static_cast<NodeId>(rng() % 128);
      const Frame f = test::forge(m.id_for(node), word);
      const Reference want = reference_signals(m, test::word_of(f));
      const MessageSpec* spec = nullptr;
      RawSignals raw{};
      ASSERT_EQ(unpack(f, spec, raw), want.status);
      Message msg;
      msg.sender = 200;  // untouched unless decoded
      ASSERT_EQ(decode(f, msg), want.status);
      if (want.status != Status::Ok) {
        EXPECT_EQ(msg.sender, 200);
        continue;
      }
      ++in_range;
      ASSERT_EQ(spec, &m);
      for (std::uint8_t i = 0; i < m.signal_count; ++i) ASSERT_EQ(raw[i], want.raw[i]) << i;
      ASSERT_EQ(msg.type, m.type);
      ASSERT_EQ(msg.sender, node);
      ASSERT_EQ(msg.counter, want.raw[kCounterSignal]);
      auto real = [&](std::uint8_t i) { return reference_real(m, want, i); };
      auto raw_of = [&](std::uint8_t i) { return want.raw[2 + i]; };
      switch (m.type) {
        case MessageType::Sync:
          ASSERT_EQ(msg.sync.tick, raw_of(0));
          ASSERT_EQ(msg.sync.step_ms, raw_of(1));
          break;
        case MessageType::ReshapeCommand:
          ASSERT_EQ(msg.reshape.epoch, raw_of(0));
          ASSERT_EQ(static_cast<int>(msg.reshape.reshape_case), raw_of(1));
          ASSERT_EQ(static_cast<int>(msg.reshape.merge), raw_of(2));
          ASSERT_EQ(static_cast<int>(msg.reshape.phase), raw_of(3));
          ASSERT_EQ(msg.reshape.spacing_m, real(4));
          ASSERT_EQ(msg.reshape.heading_deg, real(5));
          break;
        case MessageType::ObstacleReport:
          ASSERT_EQ(msg.obstacle.count, raw_of(0));
          ASSERT_EQ(msg.obstacle.distance_m, real(1));
          ASSERT_EQ(msg.obstacle.left_edge_deg, real(2));
          ASSERT_EQ(msg.obstacle.right_edge_deg, real(3));
          ASSERT_EQ(msg.obstacle.obs_angle_deg, real(4));
          break;
        case MessageType::GapReport:
          ASSERT_EQ(msg.gap.centre_x_m, real(0));
          ASSERT_EQ(msg.gap.centre_y_m, real(1));
          ASSERT_EQ(msg.gap.width_m, real(2));
          break;
        case MessageType::SlotAssignment:
          ASSERT_EQ(msg.slot.epoch, raw_of(0));
          ASSERT_EQ(msg.slot.agent, raw_of(1));
          ASSERT_EQ(msg.slot.slot, raw_of(2));
          ASSERT_EQ(msg.slot.agent_count, raw_of(3));
          break;
        case MessageType::AgentPose:
          ASSERT_EQ(msg.pose.x_m, real(0));
          ASSERT_EQ(msg.pose.y_m, real(1));
          ASSERT_EQ(msg.pose.heading_deg, real(2));
          break;
        case MessageType::AgentMotion:
          ASSERT_EQ(msg.motion.vx_mps, real(0));
          ASSERT_EQ(msg.motion.vy_mps, real(1));
          ASSERT_EQ(static_cast<int>(msg.motion.mode), raw_of(2));
          ASSERT_EQ(static_cast<int>(msg.motion.role), raw_of(3));
          ASSERT_EQ(msg.motion.leader, raw_of(4));
          ASSERT_EQ(msg.motion.slot, raw_of(5));
          break;
        case MessageType::Heartbeat:
          ASSERT_EQ(msg.heartbeat.uptime_s, raw_of(0));
          ASSERT_EQ(msg.heartbeat.health, raw_of(1));
          ASSERT_EQ(static_cast<int>(msg.heartbeat.mode), raw_of(2));
          ASSERT_EQ(msg.heartbeat.rejected, raw_of(3));
          ASSERT_EQ(static_cast<int>(msg.heartbeat.failsafe), raw_of(4));
          ASSERT_EQ(msg.heartbeat.leader, raw_of(5));
          break;
      }
    }
    EXPECT_GE(in_range, 10000);  // the in-range half, at least
  }
}

TEST(SignalCodec, PackLeavesUnusedBitsZero) {
  for (const MessageSpec& m : kMessages) {
    RawSignals raw{};
    for (std::uint8_t i = 2; i < m.signal_count; ++i) raw[i] = m.signals[i].raw_min();
    Frame f;
    ASSERT_EQ(pack(m, 127, 15, raw, f), Status::Ok);
    std::uint64_t used = 0;
    for (std::uint8_t i = 0; i < m.signal_count; ++i) used = test::put(used, m.signals[i], -1);
    EXPECT_EQ(test::word_of(f) & ~used, 0u) << m.name;
  }
}

TEST(SignalCodec, PackRejectsRawOutOfRange) {
  const MessageSpec& m = *find_spec(MessageType::AgentMotion);
  RawSignals raw{};
  raw[2 + 2] = 8;  // Mode
  Frame f;
  EXPECT_EQ(pack(m, 1, 0, raw, f), Status::OutOfRange);
  raw[2 + 2] = -1;
  EXPECT_EQ(pack(m, 1, 0, raw, f), Status::OutOfRange);
  raw[2 + 2] = 7;
  EXPECT_EQ(pack(m, 1, 0, raw, f), Status::Ok);
  EXPECT_EQ(pack(m, 128, 0, raw, f), Status::BadNodeId);
}

TEST(SignalCodec, PackRejectsSpecWithTooManySignals) {
  static constexpr SignalSpec kNine[] = {
      kCrcSignalSpec,     kCounterSignalSpec, kCounterSignalSpec,
      kCounterSignalSpec, kCounterSignalSpec, kCounterSignalSpec,
      kCounterSignalSpec, kCounterSignalSpec, kCounterSignalSpec};
  const MessageSpec bogus{MessageType::Heartbeat, "Bogus", 4, 0, "agent", "", kNine, 9,
                          Protection::E2E};
  Frame f;
  EXPECT_EQ(pack(bogus, 1, 0, RawSignals{}, f), Status::OutOfRange);
}

TEST(SignalCodec, PackHandlesAFullWidthSignal) {
  // Not used by the message set, but the packer must not shift by 64.
  static constexpr SignalSpec kWide[] = {
      kCrcSignalSpec, kCounterSignalSpec, {"Wide", 0, 64, true, false, 1, 0, -5, 5, "", ""}};
  const MessageSpec wide{MessageType::Heartbeat, "Wide", 4, 0, "agent", "", kWide, 3,
                         Protection::E2E};
  RawSignals raw{};
  raw[2] = -1;
  Frame f;
  ASSERT_EQ(pack(wide, 1, 0, raw, f), Status::Ok);
  for (std::size_t i = 1; i < 8; ++i) EXPECT_EQ(f.data[i], 0xFF);
}

TEST(SignalCodec, FrameCrcMatchesReference) {
  std::mt19937 rng(7);
  for (int n = 0; n < 200000; ++n) {
    Frame f;
    f.id = static_cast<std::uint32_t>(rng()) & kExtendedIdMask;
    for (auto& b : f.data) b = static_cast<std::uint8_t>(rng());
    ASSERT_EQ(frame_crc(f.id, f.data), test::reference_crc8(test::protected_bytes(f.id, f)));
  }
}

}  // namespace
}  // namespace swarm::can
