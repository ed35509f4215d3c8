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

namespace swarm::can {

inline constexpr std::uint8_t kMaxFdBytes = 64;

// A frame as a CAN FD controller hands it over: classic (fd false, up to 8 bytes) or CAN FD
// (fd true, up to 64 bytes). The secured swarm frames are CAN FD with 12 bytes
// (message_set.hpp); the receiver checks the kind and the length against the message table.
struct WireFrame {
  std::uint32_t id = 0;
  bool extended = true;
  bool fd = false;
  std::uint8_t len = 0;  // data bytes used
  std::array<std::uint8_t, kMaxFdBytes> data{};
};

}  // namespace swarm::can
