#pragma once
// CRC-8 SAE J1850 (poly 0x1D, init 0xFF, final XOR 0xFF), as AUTOSAR Crc_CalculateCRC8,
// the checksum of E2E profile 1. Check value of "123456789" is 0x4B.
#include <cstddef>
#include <cstdint>

namespace swarm::can {

inline constexpr std::uint8_t kCrc8Init = 0xFF;
inline constexpr std::uint8_t kCrc8FinalXor = 0xFF;

// Feeds bytes into a running (un-finalised) CRC register.
constexpr std::uint8_t crc8_update(std::uint8_t crc, const std::uint8_t* bytes, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    crc = static_cast<std::uint8_t>(crc ^ bytes[i]);
    for (int bit = 0; bit < 8; ++bit) {
      const unsigned shifted = static_cast<unsigned>(crc) << 1u;
      crc = static_cast<std::uint8_t>((crc & 0x80u) != 0 ? (shifted ^ 0x1Du) : shifted);
    }
  }
  return crc;
}

constexpr std::uint8_t crc8_sae_j1850(const std::uint8_t* bytes, std::size_t n) {
  return static_cast<std::uint8_t>(crc8_update(kCrc8Init, bytes, n) ^ kCrc8FinalXor);
}

}  // namespace swarm::can
