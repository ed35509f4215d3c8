#pragma once
// CRC-8 SAE J1850 (poly 0x1D, init 0xFF, final XOR 0xFF), as AUTOSAR Crc_CalculateCRC8,
// the checksum of E2E profile 1. Check value of "123456789" is 0x4B.
#include <array>
#include <cstddef>
#include <cstdint>

namespace swarm::can {

inline constexpr std::uint8_t kCrc8Init = 0xFF;
inline constexpr std::uint8_t kCrc8FinalXor = 0xFF;

// One table lookup per byte instead of eight shift-and-XOR steps (the receive path checks the
// CRC of every frame of every neighbour): entry b is the register after feeding byte b into a
// zero register, built at compile time from the polynomial. Same values as the bitwise form,
// which tests/can_protocol keeps as the reference.
constexpr std::array<std::uint8_t, 256> make_crc8_table() {
  std::array<std::uint8_t, 256> table{};
  for (unsigned b = 0; b < 256; ++b) {
    unsigned crc = b;
    for (int bit = 0; bit < 8; ++bit)
      crc = (crc & 0x80u) != 0 ? ((crc << 1u) ^ 0x1Du) : (crc << 1u);
    table[b] = static_cast<std::uint8_t>(crc);
  }
  return table;
}

inline constexpr std::array<std::uint8_t, 256> kCrc8Table = make_crc8_table();

// Feeds bytes into a running (un-finalised) CRC register.
constexpr std::uint8_t crc8_update(std::uint8_t crc, const std::uint8_t* bytes, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) crc = kCrc8Table[static_cast<std::uint8_t>(crc ^ bytes[i])];
  return crc;
}

// The register after feeding n zero bytes into register r, for every r: the register is
// linear in what it is fed (entry a ^ b is entry a ^ entry b), so a run of bytes can be fed
// into a zero register on its own and joined afterwards through this table, which lets
// independent runs go on at once instead of one lookup waiting for the one before.
constexpr std::array<std::uint8_t, 256> make_crc8_zeros_table(std::size_t n) {
  std::array<std::uint8_t, 256> table{};
  for (unsigned r = 0; r < 256; ++r) {
    auto crc = static_cast<std::uint8_t>(r);
    for (std::size_t i = 0; i < n; ++i) crc = kCrc8Table[crc];
    table[r] = crc;
  }
  return table;
}

constexpr std::uint8_t crc8_sae_j1850(const std::uint8_t* bytes, std::size_t n) {
  return static_cast<std::uint8_t>(crc8_update(kCrc8Init, bytes, n) ^ kCrc8FinalXor);
}

}  // namespace swarm::can
