#pragma once
// A classic CAN frame as it is on the wire: 29-bit identifier, up to 8 data bytes.
#include <array>
#include <cstdint>

namespace swarm::can {

inline constexpr std::uint8_t kMaxDlc = 8;

struct Frame {
  std::uint32_t id = 0;  // 29-bit identifier when extended, 11-bit otherwise
  std::uint8_t dlc = 0;
  bool extended = true;
  std::array<std::uint8_t, kMaxDlc> data{};

  friend constexpr bool operator==(const Frame&, const Frame&) = default;
};

}  // namespace swarm::can
