// libFuzzer harness of the candump -L line path: swarm_decode's input (LineSplitter, then
// LogDecoder: parse_candump_line, decode_record, human_line, json_record) and the line writer
// the simulator's log uses (format_candump_line). Beyond "no crash, no sanitizer report", it
// checks what a user of the output relies on:
//
//   - a message for stderr is printable ASCII, one line, bounded (what it quotes of the input
//     is escaped and cut);
//   - an output line is valid UTF-8, one line; with --json it parses back as one JSON object;
//   - a line that parses prints back (record_frame_text, format_candump_line) as text that
//     parses to the same record: nothing is lost on the way, the DLC suffix included;
//   - any frame the writer formats, at any timestamp, parses back to that frame;
//   - the splitter hands on lines no longer than its cap, whose lengths add up to the input.
//
// Input layout: byte 0 picks the splitter's cap and the chunk size, then the bytes are a log.
// The same bytes also make one frame for the writer check.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

#include "candump_format.hpp"
#include "decode_output.hpp"
#include "line_splitter.hpp"
#include "log_decoder.hpp"

namespace {

using namespace swarm::tools;

[[noreturn]] void fail(const char* what, std::string_view detail) {
  std::fprintf(stderr, "candump_fuzz: %s: %.*s\n", what, static_cast<int>(detail.size()),
               detail.data());
  std::abort();
}

bool valid_utf8(std::string_view s) {
  std::size_t i = 0;
  while (i < s.size()) {
    const auto c = static_cast<unsigned char>(s[i]);
    std::size_t n = c < 0x80           ? 1
                    : (c >> 5) == 0x6  ? 2
                    : (c >> 4) == 0xE  ? 3
                    : (c >> 3) == 0x1E ? 4
                                       : 0;
    if (n == 0 || i + n > s.size()) return false;
    std::uint32_t cp = n == 1 ? c : n == 2 ? (c & 0x1Fu) : n == 3 ? (c & 0x0Fu) : (c & 0x07u);
    for (std::size_t k = 1; k < n; ++k) {
      const auto b = static_cast<unsigned char>(s[i + k]);
      if ((b >> 6) != 0x2) return false;
      cp = (cp << 6) | (b & 0x3Fu);
    }
    const std::uint32_t min[] = {0, 0, 0x80, 0x800, 0x10000};
    if (cp < min[n] || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return false;
    i += n;
  }
  return true;
}

void check_message(std::string_view err) {
  std::size_t line_start = 0;
  for (std::size_t i = 0; i < err.size(); ++i) {
    const auto c = static_cast<unsigned char>(err[i]);
    if (c == '\n') {
      if (i - line_start > 700) fail("message line too long", err.substr(line_start, 200));
      line_start = i + 1;
    } else if (c < 0x20 || c >= 0x7F) {
      fail("message holds a byte that is not printable ASCII", err);
    }
  }
  if (!err.empty() && err.back() != '\n') fail("message does not end its line", err);
}

void check_output(std::string_view out, bool json) {
  if (out.empty()) return;
  if (out.back() != '\n' || out.find('\n') != out.size() - 1) fail("output is not one line", out);
  if (!valid_utf8(out)) fail("output is not UTF-8", out);
  if (json) {
    const auto j = nlohmann::json::parse(out, nullptr, false);
    if (j.is_discarded() || !j.is_object()) fail("--json output does not parse back", out);
  }
}

bool same(const CandumpRecord& a, const CandumpRecord& b) {
  return a.kind == b.kind && a.id == b.id && a.extended == b.extended && a.dlc == b.dlc &&
         a.len == b.len && std::memcmp(a.data.data(), b.data.data(), a.len) == 0 &&
         (a.kind != CandumpKind::Fd || a.fd_flags == b.fd_flags);
}

// A parsed line prints back to text that parses to the same record.
void check_round_trip(const std::string& line) {
  CandumpRecord rec;
  std::string error;
  if (!parse_candump_line(line, rec, error)) return;
  const std::string token = record_frame_text(rec);
  const std::string again = "(0000000001.000000) " + rec.iface + " " + token;
  CandumpRecord back;
  if (!parse_candump_line(again, back, error)) fail("printed frame does not parse", again);
  if (!same(rec, back)) fail("printed frame parses to another record", line + " -> " + again);
  if (rec.kind == CandumpKind::Classic) {
    const std::string written = format_candump_line(rec.t_us, rec.iface, rec.frame());
    if (!parse_candump_line(written, back, error)) fail("written line does not parse", written);
    if (!same(rec, back) || back.t_us != rec.t_us || back.iface != rec.iface) {
      fail("written line parses to another record", line + " -> " + written);
    }
  }
}

// Any frame the writer formats parses back to that frame.
void check_writer(const std::uint8_t* data, std::size_t size) {
  std::uint8_t b[22] = {};
  std::memcpy(b, data, size < sizeof b ? size : sizeof b);
  swarm::can::Frame f;
  std::uint32_t id = 0;
  std::uint64_t t_us = 0;
  std::memcpy(&id, b, 4);
  std::memcpy(&t_us, b + 4, 8);
  f.extended = (b[12] & 1) != 0;
  f.id = id & (f.extended ? 0x1FFFFFFFu : 0x7FFu);
  f.dlc = b[13];
  std::memcpy(f.data.data(), b + 14, 8);
  const std::string line = format_candump_line(t_us, "vcan0", f);
  CandumpRecord r;
  std::string error;
  if (!parse_candump_line(line, r, error)) fail("writer line does not parse", line + ": " + error);
  const std::uint8_t dlc = f.dlc > 15 ? 15 : f.dlc;
  const std::size_t n = dlc > 8 ? 8 : dlc;
  if (r.t_us != t_us || r.id != f.id || r.extended != f.extended || r.dlc != dlc || r.len != n ||
      std::memcmp(r.data.data(), f.data.data(), n) != 0 || r.kind != CandumpKind::Classic) {
    fail("writer line parses to another frame", line);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  check_writer(data, size);
  if (size == 0) return 0;
  const std::size_t cap = 16 + data[0] * 2u;  // 16..526 bytes: the cut path is reached
  const std::size_t chunk = 1 + data[0] % 61u;
  const std::string_view log(reinterpret_cast<const char*>(data) + 1, size - 1);

  // The splitter at a small cap, chunk by chunk: bounded lines, lengths that add up.
  LineSplitter small(cap);
  std::uint64_t total = 0, lines = 0;
  const auto count = [&](std::string_view line, std::uint64_t length) {
    if (line.size() > cap || line.size() > length) fail("splitter line over its cap", line);
    if (length <= cap && line.size() != length) fail("splitter cut a short line", line);
    if (line.find('\n') != std::string_view::npos) fail("splitter line holds a newline", line);
    total += length;
    ++lines;
  };
  for (std::size_t at = 0; at < log.size(); at += chunk) small.push(log.substr(at, chunk), count);
  small.finish(count);
  std::uint64_t newlines = 0;
  for (const char c : log) newlines += c == '\n' ? 1 : 0;
  if (total + newlines != log.size()) fail("splitter lost bytes", log.substr(0, 200));

  // swarm_decode as the program runs it, text and JSON, with the production cap.
  for (const bool json : {false, true}) {
    LineSplitter splitter;
    LogDecoder decoder(json, "<fuzz>");
    const auto on_line = [&](std::string_view line, std::uint64_t length) {
      std::string out, err;
      decoder.line(line, length, out, err);
      check_message(err);
      check_output(out, json);
      if (!json && length == line.size()) check_round_trip(std::string(line));
    };
    splitter.push(log, on_line);
    splitter.finish(on_line);
  }
  return 0;
}
