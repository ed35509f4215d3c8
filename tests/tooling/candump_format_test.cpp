// The candump -L line format: formatting exactly as can-utils prints, and parsing back.
#include <gtest/gtest.h>

#include <random>

#include "can_protocol/messages.hpp"
#include "candump_format.hpp"

namespace swarm::tools {
namespace {

using swarm::can::Frame;

Frame make(std::uint32_t id, bool ext, std::uint8_t dlc, std::initializer_list<std::uint8_t> d) {
  Frame f;
  f.id = id;
  f.extended = ext;
  f.dlc = dlc;
  std::size_t i = 0;
  for (std::uint8_t b : d) f.data[i++] = b;
  return f;
}

CandumpRecord parse_ok(const std::string& line) {
  CandumpRecord r;
  std::string err;
  EXPECT_TRUE(parse_candump_line(line, r, err)) << line << ": " << err;
  return r;
}

std::string parse_error(const std::string& line) {
  CandumpRecord r;
  std::string err;
  EXPECT_FALSE(parse_candump_line(line, r, err)) << line;
  EXPECT_FALSE(err.empty());
  return err;
}

TEST(CandumpFormat, ExtendedFrameExactly) {
  const Frame f = make(0x0C800001, true, 8, {0x01, 0x23, 0x45, 0x67, 0x89, 0xAB, 0xCD, 0xEF});
  EXPECT_EQ(format_candump_line(1020000, "vcan0", f),
            "(0000000001.020000) vcan0 0C800001#0123456789ABCDEF");
  EXPECT_EQ(format_candump_frame(f), "0C800001#0123456789ABCDEF");
}

TEST(CandumpFormat, StandardFrameThreeDigits) {
  EXPECT_EQ(format_candump_line(0, "can0", make(0x12, false, 2, {0xAB, 0x0C})),
            "(0000000000.000000) can0 012#AB0C");
  EXPECT_EQ(format_candump_line(0, "can0", make(0x7FF, false, 0, {})),
            "(0000000000.000000) can0 7FF#");
}

TEST(CandumpFormat, ShortDlcAndLen8Dlc) {
  EXPECT_EQ(format_candump_frame(make(0x1, true, 3, {1, 2, 3, 4})), "00000001#010203");
  Frame f = make(0x1FFFFFFF, true, 9, {1, 2, 3, 4, 5, 6, 7, 8});
  EXPECT_EQ(format_candump_frame(f), "1FFFFFFF#0102030405060708_9");
  f.dlc = 15;
  EXPECT_EQ(format_candump_frame(f), "1FFFFFFF#0102030405060708_F");
  f.dlc = 200;
  EXPECT_EQ(format_candump_frame(f), "1FFFFFFF#0102030405060708_F");
}

TEST(CandumpFormat, TimestampsUseIntegerMicroseconds) {
  const Frame f = make(0x100, false, 0, {});
  EXPECT_EQ(format_candump_line(999999, "x", f), "(0000000000.999999) x 100#");
  EXPECT_EQ(format_candump_line(1700000000123456ull, "x", f), "(1700000000.123456) x 100#");
  EXPECT_EQ(format_candump_line(12345678901000000ull, "x", f), "(12345678901.000000) x 100#");
  EXPECT_EQ(candump_us_from_seconds(1.02), 1020000u);
  EXPECT_EQ(candump_us_from_seconds(0.1 + 0.2), 300000u);
  EXPECT_EQ(candump_us_from_seconds(-1.0), 0u);
}

TEST(CandumpParse, FullLine) {
  const CandumpRecord r = parse_ok("(0000000001.020000) vcan0 0C800001#0123456789ABCDEF");
  EXPECT_TRUE(r.has_timestamp);
  EXPECT_EQ(r.t_us, 1020000u);
  EXPECT_EQ(r.iface, "vcan0");
  EXPECT_EQ(r.kind, CandumpKind::Classic);
  EXPECT_TRUE(r.extended);
  EXPECT_EQ(r.id, 0x0C800001u);
  EXPECT_EQ(r.dlc, 8);
  EXPECT_EQ(r.len, 8);
  EXPECT_EQ(r.data[0], 0x01);
  EXPECT_EQ(r.data[7], 0xEF);
  EXPECT_EQ(r.direction, 0);
  const Frame f = r.frame();
  EXPECT_EQ(f, make(0x0C800001, true, 8, {0x01, 0x23, 0x45, 0x67, 0x89, 0xAB, 0xCD, 0xEF}));
}

TEST(CandumpParse, RoundTripOfFormat) {
  std::mt19937_64 rng(1);
  for (int n = 0; n < 5000; ++n) {
    Frame f;
    f.extended = (rng() % 2) != 0;
    f.id = static_cast<std::uint32_t>(rng()) & (f.extended ? 0x1FFFFFFFu : 0x7FFu);
    f.dlc = static_cast<std::uint8_t>(rng() % 16);
    for (std::size_t i = 0; i < 8 && i < f.dlc; ++i) f.data[i] = static_cast<std::uint8_t>(rng());
    const std::uint64_t t = rng() % 100000000000000ull;
    const std::string line = format_candump_line(t, "can1", f);
    CandumpRecord r;
    std::string err;
    ASSERT_TRUE(parse_candump_line(line, r, err)) << line << ": " << err;
    ASSERT_EQ(r.t_us, t);
    ASSERT_EQ(r.frame(), f) << line;
    ASSERT_EQ(format_candump_line(r.t_us, r.iface, r.frame()), line);
  }
}

TEST(CandumpParse, WithoutTimestampAndWithDirection) {
  CandumpRecord r = parse_ok("can0 123#DEADBEEF");
  EXPECT_FALSE(r.has_timestamp);
  EXPECT_EQ(r.iface, "can0");
  EXPECT_FALSE(r.extended);
  EXPECT_EQ(r.id, 0x123u);
  EXPECT_EQ(r.len, 4);
  r = parse_ok("(1.5) can0 123# T");
  EXPECT_EQ(r.t_us, 1500000u);
  EXPECT_EQ(r.len, 0);
  EXPECT_EQ(r.direction, 'T');
  r = parse_ok("  (0000000002.000001)\tvcan0   0c800001#0102030405060708   R\r\n");
  EXPECT_EQ(r.t_us, 2000001u);
  EXPECT_EQ(r.id, 0x0C800001u);
  EXPECT_EQ(r.direction, 'R');
}

TEST(CandumpParse, DotSeparatedBytesAndLowerCase) {
  const CandumpRecord r = parse_ok("(1.000000) vcan0 0c800001#01.23.45.67.89.ab.cd.ef");
  EXPECT_EQ(r.len, 8);
  EXPECT_EQ(r.data[5], 0xAB);
}

TEST(CandumpParse, Len8Dlc) {
  const CandumpRecord r = parse_ok("(1.000000) vcan0 0C800001#0102030405060708_9");
  EXPECT_EQ(r.dlc, 9);
  EXPECT_EQ(r.len, 8);
  EXPECT_EQ(r.frame().dlc, 9);
  parse_error("(1.000000) vcan0 0C800001#01020304_9");  // needs 8 bytes
  parse_error("(1.000000) vcan0 0C800001#0102030405060708_8");
  parse_error("(1.000000) vcan0 0C800001#0102030405060708_");
  parse_error("(1.000000) vcan0 0C800001#0102030405060708_9A");
}

TEST(CandumpParse, CanFd) {
  const CandumpRecord r = parse_ok("(1.000000) vcan0 0C800001##1" + std::string(24, 'A'));
  EXPECT_EQ(r.kind, CandumpKind::Fd);
  EXPECT_EQ(r.fd_flags, 1);
  EXPECT_EQ(r.len, 12);
  EXPECT_EQ(parse_ok("(1.000000) vcan0 123##0").len, 0);
  EXPECT_EQ(parse_ok("(1.000000) vcan0 123##3" + std::string(128, 'f')).len, 64);
  parse_error("(1.000000) vcan0 123##");
  parse_error("(1.000000) vcan0 123##1" + std::string(18, '0'));   // 9 bytes: no such FD length
  parse_error("(1.000000) vcan0 123##1" + std::string(130, '0'));  // 65 bytes
}

TEST(CandumpParse, RemoteAndErrorFrames) {
  CandumpRecord r = parse_ok("(1.000000) vcan0 123#R");
  EXPECT_EQ(r.kind, CandumpKind::Remote);
  EXPECT_EQ(r.dlc, 0);
  r = parse_ok("(1.000000) vcan0 0C800001#R8");
  EXPECT_EQ(r.kind, CandumpKind::Remote);
  EXPECT_EQ(r.dlc, 8);
  EXPECT_TRUE(r.extended);
  r = parse_ok("(1.000000) vcan0 0C800001#R8_C");
  EXPECT_EQ(r.dlc, 12);
  parse_error("(1.000000) vcan0 123#R9");
  parse_error("(1.000000) vcan0 123#R12");
  r = parse_ok("(1.000000) vcan0 20000080#0000000000000000");
  EXPECT_EQ(r.kind, CandumpKind::Error);
  EXPECT_EQ(r.id, 0x80u);
  parse_error("(1.000000) vcan0 20000080#R");
  parse_error("(1.000000) vcan0 20000080##100");
}

TEST(CandumpParse, MalformedLines) {
  EXPECT_EQ(parse_error(""), "empty line");
  parse_error("   ");
  parse_error("(1.000000)");
  parse_error("(1.000000) vcan0");
  parse_error("(1.000000) 0C800001#00");                        // no interface
  parse_error("vcan0 0C800001");                                // no '#'
  parse_error("(1.000000) vcan0 C800001#00");                   // 7 digits
  parse_error("(1.000000) vcan0 00C800001#00");                 // 9 digits
  parse_error("(1.000000) vcan0 1234#00");                      // 4 digits
  parse_error("(1.000000) vcan0 800#00");                       // standard > 0x7FF
  parse_error("(1.000000) vcan0 8C800001#00");                  // EFF flag printed
  parse_error("(1.000000) vcan0 4C800001#00");                  // RTR flag printed
  parse_error("(1.000000) vcan0 0C80000G#00");                  // not hex
  parse_error("(1.000000) vcan0 0C800001#0");                   // odd digits
  parse_error("(1.000000) vcan0 0C800001#0G");                  // not hex
  parse_error("(1.000000) vcan0 0C800001#000102030405060708");  // 9 bytes
  parse_error("(1.000000) vcan0 0C800001#.00");                 // misplaced dots
  parse_error("(1.000000) vcan0 0C800001#00..01");
  parse_error("(1.000000) vcan0 0C800001#00.");
  parse_error("(1.000000) vcan0 0C800001#00 X");  // trailing junk
  parse_error("(1.000000) vcan0 0C800001#00 R T");
  parse_error("1.000000 vcan0 0C800001#00");     // three tokens, first is no interface
  parse_error("(1.0000000) vcan0 0C800001#00");  // 7 decimals
  parse_error("(1) vcan0 0C800001#00");
  parse_error("(1.) vcan0 0C800001#00");
  parse_error("(.5) vcan0 0C800001#00");
  parse_error("(1.5 vcan0 0C800001#00");
  parse_error("(a.000000) vcan0 0C800001#00");
  parse_error("(1.00000x) vcan0 0C800001#00");
  parse_error("(99999999999999999999.000000) vcan0 0C800001#00");  // overflow
}

TEST(CandumpParse, BlankLines) {
  EXPECT_TRUE(is_blank_line(""));
  EXPECT_TRUE(is_blank_line(" \t\r\n"));
  EXPECT_FALSE(is_blank_line(" x"));
}

TEST(CandumpParse, EncoderOutputParsesBack) {
  Frame f;
  ASSERT_EQ(swarm::can::encode(swarm::can::AgentPose{1.0f, 2.0f, 3.0f}, 5, 1, f),
            swarm::can::Status::Ok);
  const CandumpRecord r = parse_ok(format_candump_line(42, "vcan0", f));
  EXPECT_EQ(r.frame(), f);
}

TEST(HexBytes, UpperCaseNoSeparators) {
  const std::uint8_t b[] = {0x00, 0x0F, 0xA0, 0xFF};
  EXPECT_EQ(hex_bytes(b, 4), "000FA0FF");
  EXPECT_EQ(hex_bytes(b, 0), "");
}

}  // namespace
}  // namespace swarm::tools
