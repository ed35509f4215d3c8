#pragma once
// The swarm key file (issue 12; scenarios/README.md "[security]"): exactly 32 hexadecimal
// digits (either case), optionally followed by one newline. Host side: read by the simulator
// ([security] key_file) and by swarm_decode --key. Error messages say what is wrong by counts
// and positions only: the file's bytes are never quoted, printed or logged.
#include <algorithm>
#include <array>
#include <cctype>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>

#include "text_escape.hpp"

namespace swarm::keys {

using SwarmKey = std::array<std::uint8_t, 16>;

// False, with the reason in `problem` (naming the file, quoted and escaped), when the file
// cannot be read or is not a key file; the all-zero key is refused as a placeholder.
inline bool read_key_file(const std::string& path, SwarmKey& key, std::string& problem) {
  const std::string name = text::quoted_path(path);
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    problem = name + " is a directory, not a key file";
    return false;
  }
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) {
    problem = "cannot open " + name + " (" + std::strerror(errno) + ")";
    return false;
  }
  // One byte more than the longest valid file tells "too long" without reading it all.
  char buf[34];
  const std::size_t n = std::fread(buf, 1, sizeof buf, f);
  const bool failed = std::ferror(f) != 0;
  const int err = errno;
  std::fclose(f);
  if (failed) {
    problem = "cannot read " + name + " (" + std::strerror(err) + ")";
    return false;
  }
  std::size_t digits = 0;
  while (digits < n && std::isxdigit(static_cast<unsigned char>(buf[digits]))) ++digits;
  const bool ending_ok = n == 32 || (n == 33 && buf[32] == '\n');
  if (digits < 32 || !ending_ok) {
    std::string found;
    if (n == 0) {
      found = "the file is empty";
    } else if (digits < n && digits < 32 && buf[digits] == '\n') {
      found = "only " + std::to_string(digits) + " digits before the newline";
    } else if (digits < n && digits < 32) {
      found = "character " + std::to_string(digits + 1) + " is not a hexadecimal digit";
    } else if (n < 32) {
      found = "it has only " + std::to_string(n) + " characters";
    } else {
      found = "it goes on after the 32 digits and their newline";
    }
    std::fill(std::begin(buf), std::end(buf), '\0');
    problem = name + " must hold exactly 32 hexadecimal digits and a newline (" + found + ")";
    return false;
  }
  bool all_zero = true;
  const auto nibble = [](char c) {
    return static_cast<std::uint8_t>(c <= '9' ? c - '0' : (c | 0x20) - 'a' + 10);
  };
  for (std::size_t i = 0; i < key.size(); ++i) {
    key[i] = static_cast<std::uint8_t>(nibble(buf[2 * i]) << 4 | nibble(buf[2 * i + 1]));
    all_zero = all_zero && key[i] == 0;
  }
  std::fill(std::begin(buf), std::end(buf), '\0');
  if (all_zero) {
    problem = name + " holds the all-zero key, a placeholder: provision a random key";
    return false;
  }
  return true;
}

}  // namespace swarm::keys
