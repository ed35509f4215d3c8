// The plant link's layout (sim_host/plant_link.hpp): every message survives encoding,
// fragmenting and reassembly unchanged, fragments are valid CAN FD frames with the documented
// header, and malformed input is rejected and counted, never taken.
#include "sim_host/plant_link.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include "can_protocol/messages.hpp"
#include "pil/agent_config_codec.hpp"

namespace swarm::sim::plant {
namespace {

namespace pil = ::swarm::pil;

// The codec's writer into a fixed test buffer (full: the write fails).
struct BufferSink final : pil::ByteSink {
  std::array<std::uint8_t, 4096> bytes{};
  std::size_t used = 0;
  bool write(const std::uint8_t* src, std::size_t n) override {
    if (n > bytes.size() - used) return false;
    std::copy(src, src + n, bytes.begin() + static_cast<std::ptrdiff_t>(used));
    used += n;
    return true;
  }
};

bool same_bits(float a, float b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

can::Frame frame(std::uint32_t id, std::uint8_t dlc, std::uint8_t fill, bool extended = true) {
  can::Frame f;
  f.id = id;
  f.dlc = dlc;
  f.extended = extended;
  for (std::size_t i = 0; i < f.data.size(); ++i) f.data[i] = static_cast<std::uint8_t>(fill + i);
  return f;
}

Message reassemble(const std::vector<PlantFrame>& frames) {
  Reassembler r;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const Reassembler::Result res = r.add(frames[i]);
    EXPECT_EQ(res, i + 1 == frames.size() ? Reassembler::Result::Complete
                                          : Reassembler::Result::Incomplete)
        << "fragment " << i << ": " << r.last_error();
  }
  return r.message();
}

pil::TickInputs sample_input() {
  pil::TickInputs in;
  in.tick = 123456;
  in.fix = {12.5f, -3.25f, 1.0f / 3.0f, -0.0f, 3.1f, true};
  in.scan.max_range_m = 40.0f;
  in.scan.valid = true;
  for (std::size_t i = 0; i < in.scan.range_m.size(); ++i) {
    in.scan.range_m[i] = i > 100 && i < 140 ? 10.0f + 0.01f * static_cast<float>(i) : 40.0f;
  }
  in.scan.range_m[7] = std::numeric_limits<float>::quiet_NaN();
  in.scan.range_m[8] = std::numeric_limits<float>::infinity();
  in.scan.range_m[300] = -0.0f;
  in.counters = {10, 20, 1, 2, 3};
  in.tx_free = 29;
  in.rx_count = 3;
  in.rx[0] = frame(0x0C800002, 8, 1);
  in.rx[1] = frame(0x123, 2, 9, false);
  in.rx[2] = frame(0x1FFFFFFF, 0, 0);
  return in;
}

TEST(PlantLink, IdentifiersStayOutOfTheSwarmSpace) {
  for (can::NodeId n : {can::NodeId{1}, can::NodeId{64}, can::NodeId{127}}) {
    for (std::uint32_t id : {hello_id(n), done_id(n), down_id(n)}) {
      EXPECT_FALSE(can::reserved_bits_clear(id)) << std::hex << id;
      EXPECT_EQ(node_of(id), n);
      EXPECT_LE(id, can::kExtendedIdMask);
    }
  }
  EXPECT_NE(hello_id(1) & kBaseMask, done_id(1) & kBaseMask);
  EXPECT_NE(done_id(1) & kBaseMask, down_id(1) & kBaseMask);
}

TEST(PlantLink, TickInputRoundTripsBitForBit) {
  const pil::TickInputs in = sample_input();
  std::vector<PlantFrame> frames;
  encode(7, in, frames);
  ASSERT_GT(frames.size(), 1u);
  const Message m = reassemble(frames);
  ASSERT_EQ(m.kind, Kind::Tick);
  const pil::TickInputs& out = m.input;
  EXPECT_EQ(out.tick, in.tick);
  EXPECT_TRUE(same_bits(out.fix.x_m, in.fix.x_m));
  EXPECT_TRUE(same_bits(out.fix.vx_mps, in.fix.vx_mps));
  EXPECT_TRUE(same_bits(out.fix.vy_mps, in.fix.vy_mps));  // -0.0 stays -0.0
  EXPECT_EQ(out.fix.valid, in.fix.valid);
  EXPECT_TRUE(same_bits(out.scan.max_range_m, in.scan.max_range_m));
  for (std::size_t i = 0; i < in.scan.range_m.size(); ++i) {
    EXPECT_TRUE(same_bits(out.scan.range_m[i], in.scan.range_m[i])) << "beam " << i;
  }
  EXPECT_EQ(out.counters.tx_frames, in.counters.tx_frames);
  EXPECT_EQ(out.counters.bus_errors, in.counters.bus_errors);
  EXPECT_EQ(out.tx_free, in.tx_free);
  ASSERT_EQ(out.rx_count, in.rx_count);
  for (std::size_t i = 0; i < in.rx_count; ++i) EXPECT_EQ(out.rx[i], in.rx[i]) << i;
}

TEST(PlantLink, FragmentsAreValidFdFramesWithTheDocumentedHeader) {
  std::vector<PlantFrame> frames;
  encode(7, sample_input(), frames);
  std::uint32_t total = 0;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const PlantFrame& f = frames[i];
    EXPECT_EQ(f.id, down_id(7));
    const std::uint8_t len = f.len;
    EXPECT_TRUE(len == 12 || len == 16 || len == 20 || len == 24 || len == 32 || len == 48 ||
                len == 64)
        << int{len};
    if (i + 1 < frames.size()) {
      EXPECT_EQ(len, 64);
    }
    std::uint32_t tick = 0, msg_len = 0;
    std::memcpy(&tick, &f.data[0], 4);  // little-endian host
    EXPECT_EQ(tick, 123456u);
    EXPECT_EQ(f.data[4], static_cast<std::uint8_t>(Kind::Tick));
    EXPECT_EQ(f.data[5], kFormatVersion);
    EXPECT_EQ(f.data[6] | (f.data[7] << 8), static_cast<int>(i));
    std::memcpy(&msg_len, &f.data[8], 4);
    if (i == 0) total = msg_len;
    EXPECT_EQ(msg_len, total);
  }
  EXPECT_EQ(frames.size(), (total + kFragmentPayload - 1) / kFragmentPayload);
}

// A record whose tick is not the message's is refused (one tick, stated twice, must agree).
TEST(PlantLink, ATickRecordOfAnotherTickIsRefused) {
  std::vector<PlantFrame> frames;
  encode(7, sample_input(), frames);
  std::vector<std::uint8_t> body;
  for (const PlantFrame& f : frames) {
    body.insert(body.end(), f.data.begin() + kHeaderBytes, f.data.begin() + f.len);
  }
  Message m;
  std::string error;
  const std::span<const std::uint8_t> all(body);
  // The record without CRC and padding: decode it as tick 123456 (its own) and as another.
  std::size_t len = 0;
  std::memcpy(&len, &frames[0].data[8], 4);
  const auto record = all.first(len - 4);
  EXPECT_TRUE(decode_body(Kind::Tick, 123456, record, m, error)) << error;
  EXPECT_FALSE(decode_body(Kind::Tick, 123457, record, m, error));
  EXPECT_NE(error.find("record is of tick 123456"), std::string::npos) << error;
}

TEST(PlantLink, EmptyScanOfAnOpenSkyIsOneRun) {
  pil::TickInputs in;
  in.scan.range_m.fill(40.0f);
  std::vector<PlantFrame> frames;
  encode(1, in, frames);
  // The record's fixed fields (tick, fix, scan header, one run of beams, counters, free
  // mailboxes, no frame: 61 bytes) and the CRC: two fragments, not the 360 raw beams' 28.
  EXPECT_EQ(frames.size(), 2u);
}

TEST(PlantLink, BeamsRoundTripForEveryRunShape) {
  std::vector<float> beams(360);
  for (int pattern = 0; pattern < 6; ++pattern) {
    for (std::size_t i = 0; i < beams.size(); ++i) {
      switch (pattern) {
        case 0:
          beams[i] = 1.0f;
          break;
        case 1:
          beams[i] = static_cast<float>(i);
          break;
        case 2:
          beams[i] = static_cast<float>(i / 2);
          break;
        case 3:
          beams[i] = static_cast<float>(i / 3);
          break;
        case 4:
          beams[i] = (i % 7) < 4 ? 5.0f : static_cast<float>(i);
          break;
        default:
          beams[i] = i == 359 ? 2.0f : 1.0f;
          break;
      }
    }
    BufferSink sink;
    pil::Writer w(sink, nullptr, 0);
    pil::write_beams(w, beams);
    ASSERT_TRUE(w.ok());
    const std::vector<std::uint8_t> bytes(
        sink.bytes.begin(), sink.bytes.begin() + static_cast<std::ptrdiff_t>(sink.used));
    EXPECT_LE(bytes.size(), 2 + 4 * beams.size() + 2) << "pattern " << pattern;
    std::vector<float> back(beams.size(), -1.0f);
    pil::Reader r(bytes.data(), bytes.size());
    ASSERT_TRUE(pil::read_beams(r, back)) << "pattern " << pattern;
    const std::size_t pos = r.offset();
    EXPECT_EQ(pos, bytes.size());
    EXPECT_EQ(back, beams) << "pattern " << pattern;
  }
}

TEST(PlantLink, DoneAndHelloAndEndRoundTrip) {
  Done d;
  d.tick = 99;
  d.outputs.rx_taken = 4;
  d.outputs.motion_commands = 1;
  d.outputs.setpoint = {1.5f, -2.0f, 0.25f};
  d.outputs.tx_count = 2;
  d.outputs.tx[0] = frame(0x0C800003, 8, 3);
  d.outputs.tx[1] = frame(0x10C00003, 8, 5);
  d.outputs.tx_refused = 3;
  d.report.status.slot = 3;
  d.report.status.leader = 1;
  d.report.diagnostics.steps = 42;
  d.report.diagnostics.rx_rejected[2] = 7;
  d.report.slots.reset(5);
  d.report.security.counters.opened[3] = 11;
  d.report.security.id_conflict = true;
  d.report.security.last_id_conflict_tick = 321;
  std::vector<PlantFrame> frames;
  encode(3, d, frames);
  const Message m = reassemble(frames);
  ASSERT_EQ(m.kind, Kind::Done);
  EXPECT_EQ(m.tick, 99u);
  EXPECT_TRUE(pil::same_outputs(m.done.outputs, d.outputs));
  EXPECT_TRUE(same_bits(m.done.outputs.setpoint.vy_mps, -2.0f));
  EXPECT_EQ(m.done.outputs.rx_taken, 4u);
  EXPECT_EQ(m.done.outputs.tx_refused, 3u);
  EXPECT_EQ(m.done.report.status.slot, 3);
  EXPECT_EQ(m.done.report.diagnostics.steps, 42u);
  EXPECT_EQ(m.done.report.diagnostics.rx_rejected[2], 7u);
  EXPECT_EQ(m.done.report.slots.slot_of(4), 4);
  EXPECT_EQ(m.done.report.security.counters.opened[3], 11u);
  EXPECT_TRUE(m.done.report.security.id_conflict);
  EXPECT_EQ(m.done.report.security.last_id_conflict_tick, 321u);
  EXPECT_EQ(m.done.unchanged, 0);

  d.unchanged = kSameSlots | kSameStatus;
  std::vector<PlantFrame> shorter;
  encode(3, d, shorter);
  EXPECT_LT(shorter.size() * kFragmentPayload, frames.size() * kFragmentPayload + 1);
  EXPECT_EQ(reassemble(shorter).done.unchanged, kSameSlots | kSameStatus);

  Hello h{5, 5, 20, 4242, 1, 0x0123456789ABCDEFu, this_build_layout(), true, 0xDEADBEEFu};
  frames.clear();
  encode(h, frames);
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0].id, hello_id(5));
  const Message mh = reassemble(frames);
  EXPECT_EQ(mh.hello.pid, 4242u);
  EXPECT_TRUE(mh.hello.keyed);
  EXPECT_EQ(mh.hello.key_check, 0xDEADBEEFu);
  EXPECT_EQ(mh.hello.config_digest, 0x0123456789ABCDEFu);
  EXPECT_TRUE(mh.hello.layout == this_build_layout());

  frames.clear();
  encode(2, End{77, EndReason::Lost}, frames);
  const Message me = reassemble(frames);
  EXPECT_EQ(me.kind, Kind::End);
  EXPECT_EQ(me.end.reason, EndReason::Lost);
  EXPECT_EQ(me.end.tick, 77u);
}

// The bytes of one message exactly as plant_link.hpp documents them, written out by hand: the
// little-endian codec (pil/byte_stream.hpp) must produce this layout and no other.
TEST(PlantLink, HelloBytesAreTheDocumentedLayout) {
  Hello h{5,
          7,
          20,
          0x01020304u,
          0x0201,
          0x1122334455667788u,
          Layout{0x0A0B, 0x0C0D, 0x0E0F, 0x1A1B},
          true,
          0xC1C2C3C4u};
  std::vector<PlantFrame> frames;
  encode(h, frames);
  ASSERT_EQ(frames.size(), 1u);
  const std::vector<std::uint8_t> body = {
      5,    7,    20,   0,                             // node, agents, step_ms
      0x04, 0x03, 0x02, 0x01,                          // pid
      0x01, 0x02,                                      // AgentConfig block version
      0x88, 0x77, 0x66, 0x55, 0x44, 0x33, 0x22, 0x11,  // its digest
      0x0B, 0x0A, 0x0D, 0x0C, 0x0F, 0x0E, 0x1B, 0x1A,  // layout
      1,                                               // keyed
      0xC4, 0xC3, 0xC2, 0xC1};                         // key check value
  const std::uint32_t crc = crc32(body);
  std::vector<std::uint8_t> want = {0,  0,
                                    0,  0,  // tick 0
                                    1,  kFormatVersion,
                                    0,  0,  // Hello, version, fragment 0
                                    35, 0,
                                    0,  0};  // 31 body bytes + CRC
  want.insert(want.end(), body.begin(), body.end());
  for (int k = 0; k < 4; ++k) want.push_back(static_cast<std::uint8_t>(crc >> (8 * k)));
  ASSERT_EQ(frames[0].len, 48u);  // 47 bytes used: the next CAN FD length
  want.resize(48, 0);
  EXPECT_EQ(std::vector<std::uint8_t>(frames[0].data.begin(), frames[0].data.begin() + 48), want);
}

TEST(PlantLink, RejectsAndCountsMalformedFragments) {
  std::vector<PlantFrame> frames;
  encode(7, sample_input(), frames);
  ASSERT_GE(frames.size(), 3u);

  {  // a fragment missing in the middle
    Reassembler r;
    EXPECT_EQ(r.add(frames[0]), Reassembler::Result::Incomplete);
    EXPECT_EQ(r.add(frames[2]), Reassembler::Result::Rejected);
    EXPECT_EQ(r.rejected(), 1u);
    // The next message goes through.
    for (std::size_t i = 0; i + 1 < frames.size(); ++i) r.add(frames[i]);
    EXPECT_EQ(r.add(frames.back()), Reassembler::Result::Complete);
  }
  {  // a payload bit flipped: CRC
    std::vector<PlantFrame> bad = frames;
    bad[1].data[20] ^= 0x04;
    Reassembler r;
    Reassembler::Result res = Reassembler::Result::Incomplete;
    for (const PlantFrame& f : bad) res = r.add(f);
    EXPECT_EQ(res, Reassembler::Result::Rejected);
    EXPECT_EQ(r.last_error(), "CRC mismatch");
  }
  {  // unknown version, unknown kind, short frame, absurd length
    Reassembler r;
    PlantFrame f = frames[0];
    f.data[5] = 9;
    EXPECT_EQ(r.add(f), Reassembler::Result::Rejected);
    f = frames[0];
    f.data[4] = 0;
    EXPECT_EQ(r.add(f), Reassembler::Result::Rejected);
    f = frames[0];
    f.len = 8;
    EXPECT_EQ(r.add(f), Reassembler::Result::Rejected);
    f = frames[0];
    f.data[11] = 0x7F;
    EXPECT_EQ(r.add(f), Reassembler::Result::Rejected);
    EXPECT_EQ(r.rejected(), 4u);
    EXPECT_EQ(r.completed(), 0u);
  }
  {  // a message cut short by the next one is counted, the next one taken
    Reassembler r;
    r.add(frames[0]);
    for (std::size_t i = 0; i + 1 < frames.size(); ++i) r.add(frames[i]);
    EXPECT_EQ(r.add(frames.back()), Reassembler::Result::Complete);
    EXPECT_EQ(r.rejected(), 1u);
  }
}

TEST(PlantLink, BodiesThatDoNotMatchTheirKindAreRejected) {
  std::string error;
  Message m;
  const std::vector<std::uint8_t> tiny{1, 2, 3};
  EXPECT_FALSE(decode_body(Kind::Tick, 0, tiny, m, error));
  EXPECT_FALSE(error.empty());
  EXPECT_FALSE(decode_body(Kind::Done, 0, tiny, m, error));
  std::vector<std::uint8_t> end_body{9};  // no such EndReason
  EXPECT_FALSE(decode_body(Kind::End, 0, end_body, m, error));
  std::vector<std::uint8_t> long_end{0, 0};
  EXPECT_FALSE(decode_body(Kind::End, 0, long_end, m, error));
}

TEST(PlantLink, Crc32AndFnvReferenceValues) {
  const std::string check = "123456789";
  const std::span<const std::uint8_t> b(reinterpret_cast<const std::uint8_t*>(check.data()),
                                        check.size());
  EXPECT_EQ(crc32(b), 0xCBF43926u);                                  // CRC-32/ISO-HDLC check value
  EXPECT_EQ(pil::fnv1a64(b.data(), b.size()), 0x06d5573923c6cdfcu);  // of "123456789"
}

}  // namespace
}  // namespace swarm::sim::plant
