#pragma once
// Untrusted text (a log line, a flag's value) as it may go into a message on a terminal:
// printable ASCII as it is, every other byte (control characters, escape sequences, bytes of
// other encodings) as \xNN and the backslash as \\, cut after max_bytes of input with the
// full length said. The result is printable ASCII of bounded length, whatever the input.
#include <cstddef>
#include <string>
#include <string_view>

namespace swarm::text {

inline std::string escaped(std::string_view s, std::size_t max_bytes = 64) {
  static constexpr char kHex[] = "0123456789ABCDEF";
  std::string out;
  const std::size_t n = s.size() < max_bytes ? s.size() : max_bytes;
  out.reserve(n + 16);
  for (std::size_t i = 0; i < n; ++i) {
    const auto u = static_cast<unsigned char>(s[i]);
    if (u == '\\') {
      out += "\\\\";
    } else if (u >= 0x20 && u < 0x7F) {
      out += static_cast<char>(u);
    } else {
      out += "\\x";
      out += kHex[u >> 4];
      out += kHex[u & 0x0F];
    }
  }
  if (s.size() > n) out += "... (" + std::to_string(s.size()) + " bytes)";
  return out;
}

// A file path for a message: escaped as above, but a long one keeps its end, where the file's
// name is, and drops the start ("...tail", with the full length said). PATH_MAX is 4096, so
// the cut is for terminals, not for correctness; 160 bytes hold any path this project writes.
inline std::string escaped_path(std::string_view s, std::size_t max_bytes = 160) {
  if (s.size() <= max_bytes) return escaped(s, max_bytes);
  return "(" + std::to_string(s.size()) + " bytes) ..." +
         escaped(s.substr(s.size() - max_bytes), max_bytes);
}

// escaped() in single quotes, for "(got '...')".
inline std::string quoted(std::string_view s, std::size_t max_bytes = 64) {
  return "'" + escaped(s, max_bytes) + "'";
}

// escaped_path() in single quotes.
inline std::string quoted_path(std::string_view s, std::size_t max_bytes = 160) {
  return "'" + escaped_path(s, max_bytes) + "'";
}

}  // namespace swarm::text
