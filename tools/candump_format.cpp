#include "candump_format.hpp"

#include <cmath>
#include <cstdio>
#include <vector>

#include "text_escape.hpp"

namespace swarm::tools {
namespace {

constexpr char kHex[] = "0123456789ABCDEF";

// Text of the line quoted back in an error message: at most this much of a token.
constexpr std::size_t kEchoBytes = 32;

// Length of the UTF-8 sequence starting at s[i] (1..4), or 0 if it is not well-formed
// (RFC 3629: no overlong forms, no surrogates, nothing above U+10FFFF).
std::size_t utf8_sequence(std::string_view s, std::size_t i) {
  const auto b = [&](std::size_t k) { return static_cast<unsigned char>(s[k]); };
  const unsigned char c = b(i);
  if (c < 0x80) return 1;
  std::size_t n = 0;
  unsigned char lo = 0x80, hi = 0xBF;  // bounds of the second byte
  if (c >= 0xC2 && c <= 0xDF) {
    n = 2;
  } else if (c >= 0xE0 && c <= 0xEF) {
    n = 3;
    if (c == 0xE0) lo = 0xA0;
    if (c == 0xED) hi = 0x9F;
  } else if (c >= 0xF0 && c <= 0xF4) {
    n = 4;
    if (c == 0xF0) lo = 0x90;
    if (c == 0xF4) hi = 0x8F;
  } else {
    return 0;
  }
  if (i + n > s.size()) return 0;
  if (b(i + 1) < lo || b(i + 1) > hi) return 0;
  for (std::size_t k = 2; k < n; ++k) {
    if (b(i + k) < 0x80 || b(i + k) > 0xBF) return 0;
  }
  return n;
}

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

bool is_space(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\n';
}

std::vector<std::string> split_ws(const std::string& s) {
  std::vector<std::string> out;
  std::size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && is_space(s[i])) ++i;
    const std::size_t start = i;
    while (i < s.size() && !is_space(s[i])) ++i;
    if (i > start) out.push_back(s.substr(start, i - start));
  }
  return out;
}

bool parse_timestamp(const std::string& tok, std::uint64_t& t_us, std::string& error) {
  // "(" digits "." 1..6 digits ")"
  if (tok.size() < 5 || tok.front() != '(' || tok.back() != ')') {
    error = "timestamp must look like (0000000001.020000)";
    return false;
  }
  const std::string body = tok.substr(1, tok.size() - 2);
  const std::size_t dot = body.find('.');
  if (dot == std::string::npos || dot == 0 || dot + 1 == body.size()) {
    error = "timestamp must have seconds, '.', and decimals";
    return false;
  }
  // Every timestamp the writer can print (any 64-bit microsecond count) reads back, and no
  // larger one.
  constexpr std::uint64_t kMaxSec = UINT64_MAX / 1000000u;
  std::uint64_t sec = 0;
  for (std::size_t i = 0; i < dot; ++i) {
    const char c = body[i];
    if (c < '0' || c > '9') {
      error = "timestamp seconds must be decimal digits";
      return false;
    }
    const auto d = static_cast<std::uint64_t>(c - '0');
    if (sec > (kMaxSec - d) / 10u) {
      error = "timestamp too large";
      return false;
    }
    sec = sec * 10u + d;
  }
  const std::string frac = body.substr(dot + 1);
  if (frac.size() > 6) {
    error = "timestamp has more than 6 decimals";
    return false;
  }
  std::uint64_t us = 0;
  for (std::size_t i = 0; i < 6; ++i) {
    std::uint64_t d = 0;
    if (i < frac.size()) {
      const char c = frac[i];
      if (c < '0' || c > '9') {
        error = "timestamp decimals must be decimal digits";
        return false;
      }
      d = static_cast<std::uint64_t>(c - '0');
    }
    us = us * 10u + d;
  }
  if (sec == kMaxSec && us > UINT64_MAX % 1000000u) {
    error = "timestamp too large";
    return false;
  }
  t_us = sec * 1000000u + us;
  return true;
}

// Hex data bytes, optionally separated by single '.', into out[0..max). Sets n.
bool parse_data(const std::string& s, std::size_t max, std::uint8_t* out, std::size_t& n,
                std::string& error) {
  n = 0;
  std::size_t i = 0;
  while (i < s.size()) {
    if (s[i] == '.') {  // can-utils accepts one '.' between two bytes
      if (n == 0 || i + 1 == s.size() || s[i + 1] == '.') {
        error = "misplaced '.' in data";
        return false;
      }
      ++i;
      continue;
    }
    if (i + 1 >= s.size()) {
      error = "odd number of hex digits in data";
      return false;
    }
    const int hi = hex_value(s[i]);
    const int lo = hex_value(s[i + 1]);
    if (hi < 0 || lo < 0) {
      error = "data is not hex: " + text::quoted(s, kEchoBytes);
      return false;
    }
    if (n == max) {
      error = "more than " + std::to_string(max) + " data bytes";
      return false;
    }
    out[n++] = static_cast<std::uint8_t>((hi << 4) | lo);
    i += 2;
  }
  return true;
}

bool valid_fd_length(std::size_t n) {
  return n <= 8 || n == 12 || n == 16 || n == 20 || n == 24 || n == 32 || n == 48 || n == 64;
}

bool parse_frame(const std::string& tok, CandumpRecord& r, std::string& error) {
  const std::size_t hash = tok.find('#');
  if (hash == std::string::npos) {
    error = "frame must be <id>#<data>";
    return false;
  }
  const std::string id_str = tok.substr(0, hash);
  if (id_str.size() != 3 && id_str.size() != 8) {
    error = "identifier must be 3 or 8 hex digits: " + text::quoted(id_str, kEchoBytes);
    return false;
  }
  std::uint32_t id = 0;
  for (char c : id_str) {
    const int v = hex_value(c);
    if (v < 0) {
      error = "identifier is not hex: " + text::quoted(id_str, kEchoBytes);
      return false;
    }
    id = (id << 4) | static_cast<std::uint32_t>(v);
  }
  if (id_str.size() == 3) {
    if (id > 0x7FFu) {
      error = "standard identifier above 0x7FF";
      return false;
    }
    r.extended = false;
    r.id = id;
  } else {
    if ((id & 0xC0000000u) != 0) {
      error = "identifier above 29 bits (EFF/RTR flags are not printed)";
      return false;
    }
    r.extended = true;
    r.id = id & 0x1FFFFFFFu;
    if ((id & kCanErrFlag) != 0) r.kind = CandumpKind::Error;
  }

  std::string rest = tok.substr(hash + 1);
  std::size_t n = 0;
  if (!rest.empty() && rest[0] == '#') {  // CAN FD
    if (r.kind == CandumpKind::Error) {
      error = "error frame in CAN FD form";
      return false;
    }
    if (rest.size() < 2 || hex_value(rest[1]) < 0) {
      error = "CAN FD frame needs a flags digit after ##";
      return false;
    }
    r.kind = CandumpKind::Fd;
    r.fd_flags = static_cast<std::uint8_t>(hex_value(rest[1]));
    if (!parse_data(rest.substr(2), kCanFdMaxData, r.data.data(), n, error)) return false;
    if (!valid_fd_length(n)) {
      error = "no CAN FD frame has " + std::to_string(n) + " data bytes";
      return false;
    }
    r.len = static_cast<std::uint8_t>(n);
    r.dlc = r.len;
    return true;
  }

  // Optional len8_dlc suffix "_X" (X = 9..F) of classic frames.
  int dlc8 = -1;
  const std::size_t us = rest.find('_');
  if (us != std::string::npos) {
    if (us + 2 != rest.size() || hex_value(rest[us + 1]) < 9) {
      error = "DLC suffix must be _9.._F at the end";
      return false;
    }
    dlc8 = hex_value(rest[us + 1]);
    rest.resize(us);
  }

  if (!rest.empty() && (rest[0] == 'R' || rest[0] == 'r')) {  // remote frame
    if (r.kind == CandumpKind::Error) {
      error = "error frame cannot be a remote frame";
      return false;
    }
    r.kind = CandumpKind::Remote;
    r.len = 0;
    r.dlc = 0;
    if (rest.size() == 2 && rest[1] >= '0' && rest[1] <= '8') {
      r.dlc = static_cast<std::uint8_t>(rest[1] - '0');
    } else if (rest.size() != 1) {
      error = "remote frame must be R or R0..R8";
      return false;
    }
    if (dlc8 >= 0) {
      if (r.dlc != 8 && rest.size() == 2) {
        error = "DLC suffix needs a remote DLC of 8";
        return false;
      }
      r.dlc = static_cast<std::uint8_t>(dlc8);
    }
    return true;
  }

  if (!parse_data(rest, swarm::can::kMaxDlc, r.data.data(), n, error)) return false;
  r.len = static_cast<std::uint8_t>(n);
  r.dlc = r.len;
  if (dlc8 >= 0) {
    if (n != 8) {
      error = "DLC suffix _X needs exactly 8 data bytes";
      return false;
    }
    r.dlc = static_cast<std::uint8_t>(dlc8);
  }
  return true;
}

}  // namespace

swarm::can::WireFrame CandumpRecord::wire() const {
  if (kind != CandumpKind::Fd) return frame();
  swarm::can::WireFrame w;
  w.id = id;
  w.extended = extended;
  w.fd = true;
  w.len = len;
  for (std::size_t i = 0; i < len && i < w.data.size(); ++i) w.data[i] = data[i];
  return w;
}

swarm::can::Frame CandumpRecord::frame() const {
  swarm::can::Frame f;
  f.id = id;
  f.extended = extended;
  f.dlc = dlc;
  for (std::size_t i = 0; i < swarm::can::kMaxDlc && i < len; ++i) f.data[i] = data[i];
  return f;
}

std::string hex_bytes(const std::uint8_t* bytes, std::size_t n) {
  std::string s;
  s.reserve(2 * n);
  for (std::size_t i = 0; i < n; ++i) {
    s.push_back(kHex[bytes[i] >> 4]);
    s.push_back(kHex[bytes[i] & 0x0F]);
  }
  return s;
}

namespace {

// The simulator writes a line per frame: no printf on this path.
void append_hex(std::string& out, std::uint32_t v, int digits) {
  for (int i = digits - 1; i >= 0; --i) out.push_back(kHex[(v >> (4 * i)) & 0xFu]);
}

void append_decimal(std::string& out, std::uint64_t v, int width) {
  char digits[20];
  int n = 0;
  do {
    digits[n++] = static_cast<char>('0' + v % 10);
    v /= 10;
  } while (v != 0);
  for (int i = n; i < width; ++i) out.push_back('0');
  while (n > 0) out.push_back(digits[--n]);
}

void append_frame(std::string& s, const swarm::can::WireFrame& w, std::uint8_t fd_flags) {
  if (w.fd) {  // candump -L's CAN FD form: ID##<flags nibble><data>
    append_hex(s, w.extended ? (w.id & 0x1FFFFFFFu) : (w.id & 0x7FFu), w.extended ? 8 : 3);
    s += "##";
    s += kHex[fd_flags & 0x0Fu];
    const std::size_t n = w.len < kCanFdMaxData ? w.len : kCanFdMaxData;
    for (std::size_t i = 0; i < n; ++i) append_hex(s, w.data[i], 2);
    return;
  }
  const swarm::can::Frame f = w.classic();
  if (f.extended) {
    append_hex(s, f.id & 0x1FFFFFFFu, 8);
  } else {
    append_hex(s, f.id & 0x7FFu, 3);
  }
  s += '#';
  const std::size_t n = f.dlc < swarm::can::kMaxDlc ? f.dlc : swarm::can::kMaxDlc;
  for (std::size_t i = 0; i < n; ++i) append_hex(s, f.data[i], 2);
  if (f.dlc > swarm::can::kMaxDlc) {
    s += '_';
    s += kHex[f.dlc > 15 ? 15 : f.dlc];
  }
}

}  // namespace

std::string format_candump_frame(const swarm::can::WireFrame& f, std::uint8_t fd_flags) {
  std::string s;
  s.reserve(32);
  append_frame(s, f, fd_flags);
  return s;
}

void append_candump_line(std::string& s, std::uint64_t t_us, const std::string& iface,
                         const swarm::can::WireFrame& f, std::uint8_t fd_flags) {
  s += '(';
  append_decimal(s, t_us / 1000000u, 10);
  s += '.';
  append_decimal(s, t_us % 1000000u, 6);
  s += ") ";
  s += iface;
  s += ' ';
  append_frame(s, f, fd_flags);
}

std::string format_candump_line(std::uint64_t t_us, const std::string& iface,
                                const swarm::can::WireFrame& f, std::uint8_t fd_flags) {
  std::string s;
  s.reserve(48 + iface.size());
  append_candump_line(s, t_us, iface, f, fd_flags);
  return s;
}

std::uint64_t candump_us_from_seconds(double t_s) {
  if (!(t_s > 0.0)) return 0;
  return static_cast<std::uint64_t>(std::llround(t_s * 1e6));
}

const char* iface_problem(std::string_view name) {
  if (name.empty()) return "is empty";
  if (name.size() > kMaxIfaceBytes) return "is longer than 64 bytes";
  for (std::size_t i = 0; i < name.size();) {
    const auto c = static_cast<unsigned char>(name[i]);
    if (c <= 0x20 || c == 0x7F || c == '#') return "holds a blank, a control character or '#'";
    const std::size_t n = utf8_sequence(name, i);
    if (n == 0) return "is not UTF-8";
    i += n;
  }
  return nullptr;
}

bool is_blank_line(const std::string& line) {
  for (char c : line) {
    if (!is_space(c)) return false;
  }
  return true;
}

bool parse_candump_line(const std::string& line, CandumpRecord& out, std::string& error) {
  out = CandumpRecord{};
  std::vector<std::string> tok = split_ws(line);
  if (tok.empty()) {
    error = "empty line";
    return false;
  }
  std::size_t i = 0;
  if (tok[0].front() == '(') {
    if (!parse_timestamp(tok[0], out.t_us, error)) return false;
    out.has_timestamp = true;
    ++i;
  }
  if (tok.size() - i < 2) {
    error = "expected [(timestamp)] interface frame";
    return false;
  }
  out.iface = tok[i];
  if (out.iface.find('#') != std::string::npos) {
    error = "missing interface name";
    return false;
  }
  if (const char* problem = iface_problem(out.iface)) {
    error = std::string("interface name ") + problem + ": " + text::quoted(out.iface, kEchoBytes);
    return false;
  }
  if (!parse_frame(tok[i + 1], out, error)) return false;
  i += 2;
  if (i < tok.size()) {
    const std::string& d = tok[i];
    if (tok.size() == i + 1 && (d == "R" || d == "T" || d == "r" || d == "t")) {
      out.direction = static_cast<char>(d[0] & ~0x20);
    } else {
      error = "unexpected text after the frame: " + text::quoted(d, kEchoBytes);
      return false;
    }
  }
  return true;
}

}  // namespace swarm::tools
