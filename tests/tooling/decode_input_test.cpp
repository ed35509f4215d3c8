// swarm_decode's input path on hostile input: bounded lines, interface names that print,
// messages that quote the line escaped and cut, every frame printed back whole.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "candump_format.hpp"
#include "decode_output.hpp"
#include "line_splitter.hpp"
#include "log_decoder.hpp"
#include "text_escape.hpp"

namespace swarm::tools {
namespace {

struct Line {
  std::string text;
  std::uint64_t length;
};

std::vector<Line> split(const std::vector<std::string>& chunks, std::size_t cap) {
  LineSplitter s(cap);
  std::vector<Line> out;
  const auto on = [&](std::string_view l, std::uint64_t n) { out.push_back({std::string(l), n}); };
  for (const std::string& c : chunks) s.push(c, on);
  s.finish(on);
  return out;
}

TEST(LineSplitter, LinesAcrossChunksAndTheLastWithoutNewline) {
  const auto l = split({"ab", "c\nde", "f\n\ngh"}, 100);
  ASSERT_EQ(l.size(), 4u);
  EXPECT_EQ(l[0].text, "abc");
  EXPECT_EQ(l[1].text, "def");
  EXPECT_EQ(l[2].text, "");
  EXPECT_EQ(l[3].text, "gh");
  EXPECT_EQ(l[3].length, 2u);
}

TEST(LineSplitter, ALongLineIsCutAndItsLengthKept) {
  const std::string big(100000, 'x');
  const auto l = split({big.substr(0, 3000), big.substr(3000) + "\nok\n"}, 64);
  ASSERT_EQ(l.size(), 2u);
  EXPECT_EQ(l[0].text.size(), 64u);
  EXPECT_EQ(l[0].length, 100000u);
  EXPECT_EQ(l[1].text, "ok");
}

TEST(IfaceName, PrintableUtf8Only) {
  EXPECT_EQ(iface_problem("vcan0"), nullptr);
  EXPECT_EQ(iface_problem("c\xc3\xa4n0"), nullptr);  // UTF-8 is a name
  EXPECT_NE(iface_problem(""), nullptr);
  EXPECT_NE(iface_problem("vcan\xff"
                          "0"),
            nullptr);
  EXPECT_NE(iface_problem("\xc3"), nullptr);          // cut sequence
  EXPECT_NE(iface_problem("\xc0\xaf"), nullptr);      // overlong '/'
  EXPECT_NE(iface_problem("\xed\xa0\x80"), nullptr);  // surrogate
  EXPECT_NE(iface_problem("a\x1b[31m"), nullptr);
  EXPECT_NE(iface_problem("a\x7f"), nullptr);
  EXPECT_NE(iface_problem(std::string(65, 'a')), nullptr);
  EXPECT_EQ(iface_problem(std::string(64, 'a')), nullptr);
}

TEST(CandumpParse, ErrorsQuoteTheLineEscapedAndCut) {
  CandumpRecord r;
  std::string err;
  const std::string nasty = "(1.0) vcan0 123#\x1b[2J" + std::string(5000, 'Z') + "\x07";
  ASSERT_FALSE(parse_candump_line(nasty, r, err));
  EXPECT_LT(err.size(), 120u) << err;
  EXPECT_NE(err.find("\\x1B[2J"), std::string::npos) << err;
  for (const char c : err) EXPECT_TRUE(c >= 0x20 && c < 0x7F) << err;
  ASSERT_FALSE(
      parse_candump_line("(1.0) vcan\xff"
                         "0 123#00",
                         r, err));
  EXPECT_NE(err.find("not UTF-8"), std::string::npos) << err;
  EXPECT_NE(err.find("vcan\\xFF0"), std::string::npos) << err;
  ASSERT_FALSE(parse_candump_line("(1.0) vcan0 " + std::string(3000, '1') + "#00", r, err));
  EXPECT_LT(err.size(), 120u) << err;
  ASSERT_FALSE(parse_candump_line("(1.0) vcan0 123#00 " + std::string(3000, 'q'), r, err));
  EXPECT_LT(err.size(), 120u) << err;
}

TEST(CandumpParse, TimestampLimitIsTheWritersRange) {
  CandumpRecord r;
  std::string err;
  const swarm::can::Frame f{};
  const std::string max_line = format_candump_line(UINT64_MAX, "vcan0", f);
  EXPECT_EQ(max_line.substr(0, 23), "(18446744073709.551615)");
  ASSERT_TRUE(parse_candump_line(max_line, r, err)) << err;
  EXPECT_EQ(r.t_us, UINT64_MAX);
  EXPECT_FALSE(parse_candump_line("(18446744073709.551616) vcan0 000#", r, err));
  EXPECT_FALSE(parse_candump_line("(18446744073710.000000) vcan0 000#", r, err));
  EXPECT_FALSE(parse_candump_line("(99999999999999999999.0) vcan0 000#", r, err));
}

TEST(DecodeOutput, ErrorFramesKeepTheirDlcSuffix) {
  CandumpRecord r;
  std::string err;
  for (const char* token : {"20000080#0000000000000000_9", "20000004#0000080000000000_F",
                            "20000080#0000000000000000", "20000080#00"}) {
    ASSERT_TRUE(parse_candump_line(std::string("(1.000000) vcan0 ") + token, r, err)) << err;
    EXPECT_EQ(r.kind, CandumpKind::Error);
    EXPECT_EQ(record_frame_text(r), token);
    EXPECT_NE(human_line(r, decode_record(r)).find(token), std::string::npos);
  }
}

TEST(LogDecoder, JsonNeverAbortsAndMessagesAreBounded) {
  LogDecoder d(true, "<stdin>");
  std::string out, err;
  const std::string bad =
      "(1.0) vcan\xff"
      "0 123#00";
  d.line(bad, bad.size(), out, err);
  EXPECT_TRUE(out.empty());
  EXPECT_NE(err.find("<stdin>:1: malformed line: interface name is not UTF-8"), std::string::npos)
      << err;
  err.clear();
  const std::string utf8 = "(1.0) c\xc3\xa4n0 0C800001#0011223344556677";
  d.line(utf8, utf8.size(), out, err);
  EXPECT_TRUE(err.empty()) << err;
  const auto j = nlohmann::json::parse(out);
  EXPECT_EQ(j["iface"], "c\xc3\xa4n0");
  out.clear();
  d.line(std::string(4096, 'x'), 50'000'000, out, err);
  EXPECT_NE(err.find("line of 50000000 bytes"), std::string::npos) << err;
  EXPECT_LT(err.size(), 300u);
  EXPECT_EQ(d.malformed(), 2u);
}

TEST(LogDecoder, TheEchoStopsAfterAHundredLines) {
  LogDecoder d(false, "x.log");
  std::string out, err;
  for (int i = 0; i < 1000; ++i) d.line("junk", 4, out, err);
  EXPECT_EQ(d.malformed(), 1000u);
  std::size_t lines = 0;
  for (const char c : err) lines += c == '\n' ? 1 : 0;
  EXPECT_EQ(lines, LogDecoder::kMaxReported + 1);
  EXPECT_NE(err.find("further malformed lines are counted, not shown"), std::string::npos);
}

TEST(TextEscape, PrintableAsciiBounded) {
  EXPECT_EQ(text::escaped("a\\b\n\x80"), "a\\\\b\\x0A\\x80");
  EXPECT_EQ(text::escaped(std::string(10, 'a'), 4), "aaaa... (10 bytes)");
  EXPECT_EQ(text::quoted(""), "''");
  // A long path keeps its end, where the file name is (the CI checkout is deeper than ours).
  const std::string deep = "/" + std::string(300, 'd') + "/keys/swarm.key";
  EXPECT_EQ(text::escaped_path("/a/b.key"), "/a/b.key");
  EXPECT_EQ(text::escaped_path(deep, 20),
            "(" + std::to_string(deep.size()) + " bytes) ...ddddd/keys/swarm.key");
  const std::string prefix = "'(" + std::to_string(deep.size()) + " bytes) ...";
  EXPECT_EQ(text::quoted_path(deep).substr(0, prefix.size()), prefix);
  EXPECT_EQ(text::quoted_path(deep).size(), prefix.size() + 160u + 1);
}

}  // namespace
}  // namespace swarm::tools
