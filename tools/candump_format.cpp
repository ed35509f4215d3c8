#include "candump_format.hpp"

#include <cmath>
#include <cstdio>
#include <vector>

namespace swarm::tools {
namespace {

constexpr char kHex[] = "0123456789ABCDEF";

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
  std::uint64_t sec = 0;
  for (std::size_t i = 0; i < dot; ++i) {
    const char c = body[i];
    if (c < '0' || c > '9') {
      error = "timestamp seconds must be decimal digits";
      return false;
    }
    if (sec > (UINT64_MAX / 1000000u - 9u) / 10u) {
      error = "timestamp too large";
      return false;
    }
    sec = sec * 10u + static_cast<std::uint64_t>(c - '0');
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
      error = "data is not hex: '" + s + "'";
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
    error = "identifier must be 3 or 8 hex digits: '" + id_str + "'";
    return false;
  }
  std::uint32_t id = 0;
  for (char c : id_str) {
    const int v = hex_value(c);
    if (v < 0) {
      error = "identifier is not hex: '" + id_str + "'";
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

std::string format_candump_frame(const swarm::can::Frame& f) {
  char id[16];
  if (f.extended) {
    std::snprintf(id, sizeof id, "%08X", static_cast<unsigned>(f.id & 0x1FFFFFFFu));
  } else {
    std::snprintf(id, sizeof id, "%03X", static_cast<unsigned>(f.id & 0x7FFu));
  }
  const std::size_t n = f.dlc < swarm::can::kMaxDlc ? f.dlc : swarm::can::kMaxDlc;
  std::string s = id;
  s += '#';
  s += hex_bytes(f.data.data(), n);
  if (f.dlc > swarm::can::kMaxDlc) {
    s += '_';
    s += kHex[f.dlc > 15 ? 15 : f.dlc];
  }
  return s;
}

std::string format_candump_line(std::uint64_t t_us, const std::string& iface,
                                const swarm::can::Frame& f) {
  char ts[48];
  std::snprintf(ts, sizeof ts, "(%010llu.%06llu) ",
                static_cast<unsigned long long>(t_us / 1000000u),
                static_cast<unsigned long long>(t_us % 1000000u));
  return ts + iface + " " + format_candump_frame(f);
}

std::uint64_t candump_us_from_seconds(double t_s) {
  if (!(t_s > 0.0)) return 0;
  return static_cast<std::uint64_t>(std::llround(t_s * 1e6));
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
  if (!parse_frame(tok[i + 1], out, error)) return false;
  i += 2;
  if (i < tok.size()) {
    const std::string& d = tok[i];
    if (tok.size() == i + 1 && (d == "R" || d == "T" || d == "r" || d == "t")) {
      out.direction = static_cast<char>(d[0] & ~0x20);
    } else {
      error = "unexpected text after the frame: '" + d + "'";
      return false;
    }
  }
  return true;
}

}  // namespace swarm::tools
