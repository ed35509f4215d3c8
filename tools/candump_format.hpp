#pragma once
// The `candump -L` log line format (can-utils), shared by the host tools and the
// simulator's log writer:
//
//   (0000000001.020000) vcan0 0C800001#0123456789ABCDEF      classic, 29-bit identifier
//   (0000000001.020000) vcan0 123#0123                       classic, 11-bit identifier
//   (0000000001.020000) vcan0 0C800001#0123456789ABCDEF_9    classic, 8 bytes, DLC 9..15
//   (0000000001.020000) vcan0 123#R  /  123#R4                remote frame (optional DLC)
//   (0000000001.020000) vcan0 0C800001##1AABB                 CAN FD: flags nibble, then data
//   (0000000001.020000) vcan0 20000080#0000000000000000       error frame (CAN_ERR_FLAG set)
//
// The timestamp is seconds with exactly six decimals; identifiers are 3 (standard) or 8
// (extended) upper-case hex digits. The parser also accepts lines without the timestamp,
// lower-case hex, '.' between data bytes, and a trailing direction token (R or T).
#include <array>
#include <cstdint>
#include <string>
#include <string_view>

#include "can_protocol/frame.hpp"

namespace swarm::tools {

inline constexpr std::size_t kCanFdMaxData = 64;
// Longest interface name a reader takes (Linux names have at most 15 bytes; logs of other
// tools may name channels more freely).
inline constexpr std::size_t kMaxIfaceBytes = 64;
inline constexpr std::uint32_t kCanErrFlag = 0x20000000u;

enum class CandumpKind : std::uint8_t { Classic, Remote, Fd, Error };

struct CandumpRecord {
  bool has_timestamp = false;
  std::uint64_t t_us = 0;  // microseconds, as printed (no float rounding)
  std::string iface;
  CandumpKind kind = CandumpKind::Classic;
  std::uint32_t id = 0;  // 11 or 29 bits; for Error, the error class bits (flag stripped)
  bool extended = false;
  std::uint8_t dlc = 0;       // on the wire: data length, or 9..15 when given by the `_X` suffix
  std::uint8_t len = 0;       // data bytes present in `data`
  std::uint8_t fd_flags = 0;  // Fd only: BRS = 1, ESI = 2
  char direction = 0;         // 'R' or 'T' when the line has a direction token, else 0
  std::array<std::uint8_t, kCanFdMaxData> data{};

  // The classic frame as the codec sees it (meaningful for kind == Classic).
  swarm::can::Frame frame() const;
  // The frame as a CAN port carries it: CAN FD for kind == Fd, else frame().
  swarm::can::WireFrame wire() const;
};

// One `candump -L` line, without the newline: `(%010llu.%06llu) iface %08X#HEX`, `%03X` for
// standard identifiers, upper-case hex. A DLC of 9..15 prints 8 bytes and `_X` (as candump
// does for len8_dlc); larger DLC values are printed as 15. Data bytes beyond the DLC are
// not printed. A CAN FD frame prints as `%08X##<fd_flags nibble><HEX>` (fd_flags: BRS = 1,
// ESI = 2, as candump prints canfd_frame.flags).
inline constexpr std::uint8_t kFdFlagBrs = 1;
std::string format_candump_line(std::uint64_t t_us, const std::string& iface,
                                const swarm::can::WireFrame& f, std::uint8_t fd_flags = 0);
// The same line appended to `out` (a writer reusing one buffer allocates nothing per line).
void append_candump_line(std::string& out, std::uint64_t t_us, const std::string& iface,
                         const swarm::can::WireFrame& f, std::uint8_t fd_flags = 0);

// Just the frame token, e.g. `0C800001#0123456789ABCDEF` or `0C800001##1<24 hex digits>`.
std::string format_candump_frame(const swarm::can::WireFrame& f, std::uint8_t fd_flags = 0);

// Seconds to the integer microseconds candump prints (rounded to nearest; negative -> 0).
std::uint64_t candump_us_from_seconds(double t_s);

// Upper-case hex of `n` bytes, no separators.
std::string hex_bytes(const std::uint8_t* bytes, std::size_t n);

// Why `name` cannot be the interface of a log line (nullptr when it can): empty, longer than
// kMaxIfaceBytes, a control character or '#', or not UTF-8. A name that passes prints as it
// is on a terminal and in JSON.
const char* iface_problem(std::string_view name);

// True for a line holding only whitespace (skipped by readers, not an error).
bool is_blank_line(const std::string& line);

// Parses one line (a trailing "\r" or "\n" is allowed). On failure returns false and puts
// a human-readable reason into `error` (printable ASCII: what it quotes of the line is
// escaped and cut, tools/text_escape.hpp); `out` is then unspecified.
bool parse_candump_line(const std::string& line, CandumpRecord& out, std::string& error);

}  // namespace swarm::tools
