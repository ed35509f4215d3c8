// swarm_decode's output: exact physical values, value names, the human line and the JSON.
#include <gtest/gtest.h>

#include "can_protocol/messages.hpp"
#include "decode_output.hpp"

namespace swarm::tools {
namespace {

using namespace swarm::can;

CandumpRecord record_of(const Frame& f, std::uint64_t t_us = 1020000) {
  CandumpRecord r;
  std::string err;
  EXPECT_TRUE(parse_candump_line(format_candump_line(t_us, "vcan0", f), r, err)) << err;
  return r;
}

TEST(DecodeOutput, DecimalsOf) {
  EXPECT_EQ(decimals_of(1.0), 0);
  EXPECT_EQ(decimals_of(0.0), 0);
  EXPECT_EQ(decimals_of(0.01), 2);
  EXPECT_EQ(decimals_of(0.025), 3);
  EXPECT_EQ(decimals_of(kAngleLsb), 9);
  EXPECT_EQ(decimals_of(-40.5), 1);
}

TEST(DecodeOutput, PhysicalValuesAreExactDecimals) {
  const SignalSpec& x = kPoseSignals[2];
  EXPECT_EQ(physical_text(x, 1234), "12.34");
  EXPECT_EQ(physical_text(x, -524288), "-5242.88");
  EXPECT_EQ(physical_text(x, 524287), "5242.87");
  EXPECT_EQ(physical_text(x, 10), "0.1");
  EXPECT_EQ(physical_text(x, 0), "0");
  EXPECT_EQ(physical_text(x, -1), "-0.01");
  const SignalSpec& h = kPoseSignals[4];
  EXPECT_EQ(physical_text(h, 1024), "90");
  EXPECT_EQ(physical_text(h, 5), "0.439453125");
  EXPECT_EQ(physical_text(h, -2048), "-180");
  EXPECT_EQ(physical_text(h, 2047), "179.912109375");
  EXPECT_EQ(physical_text(kSyncSignals[2], 4294967295), "4294967295");
  // Every raw value of every signal: the text reads back to the raw value exactly.
  for (const MessageSpec& m : kMessages) {
    for (std::uint8_t i = 0; i < m.signal_count; ++i) {
      const SignalSpec& s = m.signals[i];
      const std::int64_t step = s.length > 20 ? 4099 : 1;
      for (std::int64_t raw = s.raw_min(); raw <= s.raw_max(); raw += step) {
        const double v = std::stod(physical_text(s, raw));
        ASSERT_EQ(std::llround((v - s.offset) / s.scale), raw) << m.name << "." << s.name;
      }
    }
  }
}

TEST(DecodeOutput, ValueNames) {
  const SignalSpec& mode = kMotionSignals[4];
  EXPECT_STREQ(value_name(mode, 1), "formation");
  EXPECT_EQ(value_name(mode, 8), nullptr);
  EXPECT_EQ(value_name(kPoseSignals[2], 0), nullptr);
}

TEST(DecodeOutput, HumanLineForAcceptedFrame) {
  Frame f;
  ASSERT_EQ(encode(AgentPose{12.34f, -5.5f, 90.0f}, 1, 3, f), Status::Ok);
  const CandumpRecord rec = record_of(f);
  const DecodeResult r = decode_record(rec);
  ASSERT_EQ(r.status, "ok");
  char crc[8];
  std::snprintf(crc, sizeof crc, "0x%02X", f.data[0]);
  EXPECT_EQ(human_line(rec, r), std::string("(0000000001.020000) vcan0 AgentPose node=1 Crc=") +
                                    crc + " Counter=3 PosX=12.34 m PosY=-5.5 m Heading=90 deg");
  ASSERT_EQ(encode(AgentMotion{0.0f, 0.0f, Mode::Queue, Role::Leader, 0, 1}, 2, 0, f), Status::Ok);
  const CandumpRecord rec2 = record_of(f);
  const std::string line = human_line(rec2, decode_record(rec2));
  EXPECT_NE(line.find("AgentMotion node=2"), std::string::npos) << line;
  EXPECT_NE(line.find(" Mode=queue Role=leader Leader=0 Slot=1"), std::string::npos) << line;
}

TEST(DecodeOutput, HumanLineForRejectedFrames) {
  Frame f;
  ASSERT_EQ(encode(Heartbeat{}, 1, 0, f), Status::Ok);
  f.data[3] ^= 1;
  CandumpRecord rec = record_of(f);
  EXPECT_EQ(human_line(rec, decode_record(rec)),
            "(0000000001.020000) vcan0 " + format_candump_frame(f) + " REJECTED bad_crc");
  std::string err;
  ASSERT_TRUE(parse_candump_line("vcan0 123#11", rec, err));
  EXPECT_EQ(human_line(rec, decode_record(rec)), "vcan0 123#11 REJECTED not_extended");
  // CAN FD: a secured message (AgentPose) of the wrong length, and a message that is never FD.
  ASSERT_TRUE(parse_candump_line("(1.0) vcan0 0C800001##1AABB", rec, err));
  EXPECT_EQ(human_line(rec, decode_record(rec)),
            "(0000000001.000000) vcan0 0C800001##1AABB REJECTED wrong_dlc");
  ASSERT_TRUE(parse_candump_line("(1.0) vcan0 00040000##1AABB", rec, err));
  EXPECT_EQ(human_line(rec, decode_record(rec)),
            "(0000000001.000000) vcan0 00040000##1AABB REJECTED can_fd");
  ASSERT_TRUE(parse_candump_line("(1.0) vcan0 0C800001#R8", rec, err));
  EXPECT_EQ(decode_record(rec).status, "remote_frame");
  EXPECT_EQ(record_frame_text(rec), "0C800001#R8");
  ASSERT_TRUE(parse_candump_line("(1.0) vcan0 20000004#0004000000000000", rec, err));
  EXPECT_EQ(decode_record(rec).status, "error_frame");
  EXPECT_EQ(record_frame_text(rec), "20000004#0004000000000000");
  ASSERT_TRUE(parse_candump_line("(1.0) vcan0 0C800001#0102030405060708_9", rec, err));
  EXPECT_EQ(decode_record(rec).status, "wrong_dlc");
  EXPECT_EQ(record_frame_text(rec), "0C800001#0102030405060708_9");
}

TEST(DecodeOutput, Json) {
  Frame f;
  ASSERT_EQ(encode(AgentMotion{1.5f, -0.25f, Mode::Formation, Role::Follower, 1, 2}, 7, 5, f),
            Status::Ok);
  const CandumpRecord rec = record_of(f, 1250000);
  const auto j = json_record(rec, decode_record(rec), 12);
  EXPECT_EQ(j["line"], 12);
  EXPECT_EQ(j["t"], 1.25);
  EXPECT_EQ(j["iface"], "vcan0");
  EXPECT_EQ(j["id"], f.id);
  EXPECT_EQ(j["extended"], true);
  EXPECT_EQ(j["dlc"], 8);
  EXPECT_EQ(j["data"], hex_bytes(f.data.data(), 8));
  EXPECT_EQ(j["status"], "ok");
  EXPECT_EQ(j["message"], "AgentMotion");
  EXPECT_EQ(j["sender"], 7);
  const auto& s = j["signals"];
  EXPECT_EQ(s["Crc"]["raw"], f.data[0]);
  EXPECT_EQ(s["Counter"]["value"], 5);
  EXPECT_EQ(s["VelX"]["raw"], 150);
  EXPECT_EQ(s["VelX"]["value"].dump(), "1.5");
  EXPECT_EQ(s["VelX"]["unit"], "m/s");
  EXPECT_EQ(s["VelY"]["value"].dump(), "-0.25");
  EXPECT_EQ(s["Mode"]["label"], "formation");
  EXPECT_EQ(s.begin().key(), "Crc") << "signals in table order";
  // Rejected: no message, no signals.
  Frame g = f;
  g.dlc = 7;
  const CandumpRecord bad = record_of(g);
  const auto k = json_record(bad, decode_record(bad), 1);
  EXPECT_EQ(k["status"], "wrong_dlc");
  EXPECT_EQ(k["data"].get<std::string>().size(), 14u);
  EXPECT_FALSE(k.contains("signals"));
  CandumpRecord nots;
  std::string err;
  ASSERT_TRUE(parse_candump_line("vcan0 123#", nots, err));
  EXPECT_TRUE(json_record(nots, decode_record(nots), 1)["t"].is_null());
}

TEST(DecodeOutput, JsonValuesPrintExactly) {
  Frame f;
  ASSERT_EQ(encode(GapReport{-1234.56f, 0.07f, 0.025f}, 1, 0, f), Status::Ok);
  const CandumpRecord rec = record_of(f);
  const auto j = json_record(rec, decode_record(rec), 1);
  EXPECT_EQ(j["signals"]["CentreX"]["value"].dump(), "-1234.56");
  EXPECT_EQ(j["signals"]["CentreY"]["value"].dump(), "0.07");
  EXPECT_EQ(j["signals"]["Width"]["value"].dump(), "0.025");
}

}  // namespace
}  // namespace swarm::tools
