#include "sim_host/candump_log.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "can_protocol/identifier.hpp"

namespace swarm::sim {
namespace {

can::Frame frame(std::uint32_t id, bool extended, std::vector<std::uint8_t> bytes) {
  can::Frame f;
  f.id = id;
  f.extended = extended;
  f.dlc = static_cast<std::uint8_t>(bytes.size());
  for (std::size_t i = 0; i < bytes.size(); ++i) f.data[i] = bytes[i];
  return f;
}

// The line the log writer writes for one frame at t_ns, without its newline (the format is
// tools/candump_format.hpp's; what the writer adds is the nanosecond-to-microsecond cut).
std::string written_line(const can::Frame& f, std::uint64_t t_ns, const std::string& iface) {
  std::ostringstream out;
  CandumpLogWriter w(out, iface);
  w.write(f, t_ns);
  std::string s = out.str();
  EXPECT_FALSE(s.empty());
  EXPECT_EQ(s.back(), '\n');
  if (!s.empty()) s.pop_back();
  return s;
}

TEST(CandumpFormat, ExtendedFrame) {
  const auto f = frame(can::make_id(3, can::MessageType::AgentPose, 5), true,
                       {0x01, 0x23, 0x45, 0x67, 0x89, 0xAB, 0xCD, 0xEF});
  EXPECT_EQ(written_line(f, 1'234'567'890, "vcan0"),
            "(0000000001.234567) vcan0 0C800005#0123456789ABCDEF");
}

TEST(CandumpFormat, StandardFrameAndEmptyData) {
  EXPECT_EQ(written_line(frame(0x123, false, {}), 0, "can1"), "(0000000000.000000) can1 123#");
  EXPECT_EQ(written_line(frame(0x00A, false, {0xde, 0xad}), 0, "can1"),
            "(0000000000.000000) can1 00A#DEAD");
  EXPECT_EQ(written_line(frame(0x5, true, {}), 0, "vcan0"), "(0000000000.000000) vcan0 00000005#");
}

TEST(CandumpFormat, TimestampTruncatesToMicroseconds) {
  const auto f = frame(0x1, false, {0x00});
  EXPECT_EQ(written_line(f, 999, "x"), "(0000000000.000000) x 001#00");
  EXPECT_EQ(written_line(f, 1'999, "x"), "(0000000000.000001) x 001#00");
  EXPECT_EQ(written_line(f, 59'999'999'999, "x"), "(0000000059.999999) x 001#00");
  EXPECT_EQ(written_line(f, 60'000'000'000, "x"), "(0000000060.000000) x 001#00");
  EXPECT_EQ(written_line(f, 1'436'509'052'249'713'123ull, "x"), "(1436509052.249713) x 001#00");
}

TEST(CandumpFormat, IdentifierMaskedToItsWidth) {
  EXPECT_EQ(written_line(frame(0xFFFFFFFF, true, {}), 0, "v"), "(0000000000.000000) v 1FFFFFFF#");
  EXPECT_EQ(written_line(frame(0xFFFF, false, {}), 0, "v"), "(0000000000.000000) v 7FF#");
}

TEST(CandumpWriter, WritesOneLinePerDeliveredFrame) {
  std::ostringstream out;
  CandumpLogWriter w(out, "vcan0");
  std::vector<DeliveredFrame> d = {
      {frame(can::make_id(0, can::MessageType::Sync, 0), true, {1, 2}), kExternalSender, 131'000},
      {frame(0x7FF, false, {}), 0, 20'000'000'500},
  };
  w.write(d);
  w.write(frame(0x42, false, {0xFF}), 3'000'000'000);
  w.flush();
  EXPECT_EQ(out.str(),
            "(0000000000.000131) vcan0 00040000#0102\n"
            "(0000000020.000000) vcan0 7FF#\n"
            "(0000000003.000000) vcan0 042#FF\n");
  EXPECT_EQ(w.lines_written(), 3u);
  EXPECT_EQ(w.interface_name(), "vcan0");
}

TEST(CandumpWriter, FileIsBufferedUntilFlush) {
  const std::filesystem::path path =
      std::filesystem::path(::testing::TempDir()) / "candump_log_test.log";
  {
    CandumpLogWriter w(path.string(), "vcan0");
    for (int i = 0; i < 100; ++i)
      w.write(frame(0x100, false, {static_cast<std::uint8_t>(i)}), 1000ull * i);
    EXPECT_EQ(std::filesystem::file_size(path), 0u);  // still in the 64 KiB buffer
    w.flush();
    EXPECT_EQ(std::filesystem::file_size(path),
              100u * std::string("(0000000000.000000) vcan0 100#00\n").size());
    w.write(frame(0x101, false, {}), 5'000'000);
  }  // the destructor flushes the rest
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  ASSERT_EQ(lines.size(), 101u);
  EXPECT_EQ(lines[0], "(0000000000.000000) vcan0 100#00");
  EXPECT_EQ(lines[99], "(0000000000.000099) vcan0 100#63");
  EXPECT_EQ(lines[100], "(0000000000.005000) vcan0 101#");
  std::filesystem::remove(path);
}

TEST(CandumpWriter, RejectsBadInterfaceAndUnwritablePath) {
  std::ostringstream out;
  EXPECT_THROW(CandumpLogWriter(out, ""), std::invalid_argument);
  EXPECT_THROW(CandumpLogWriter(out, "vcan 0"), std::invalid_argument);
  EXPECT_THROW(CandumpLogWriter("/nonexistent-dir/x/y.log", "vcan0"), std::runtime_error);
}

TEST(CandumpWriter, FailedStreamThrows) {
  std::ostringstream out;
  CandumpLogWriter w(out, "vcan0");
  out.setstate(std::ios::badbit);
  EXPECT_THROW(w.write(frame(1, false, {}), 0), std::runtime_error);
}

}  // namespace
}  // namespace swarm::sim
