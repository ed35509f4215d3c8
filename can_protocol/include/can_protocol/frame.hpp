#pragma once
// A classic CAN frame as it is on the wire: 29-bit identifier, up to 8 data bytes.
#include <array>
#include <cstddef>
#include <cstdint>
#include <type_traits>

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

// A classic frame's 8 data bytes from `from`: one block copy at run time (the byte loop stays
// eight loads and stores; the receive path copies every frame heard), the loop in a constant
// expression.
constexpr void copy_classic_bytes(const std::uint8_t* from, std::array<std::uint8_t, kMaxDlc>& to) {
  if (std::is_constant_evaluated()) {
    for (std::size_t i = 0; i < kMaxDlc; ++i) to[i] = from[i];
  } else {
    __builtin_memcpy(to.data(), from, kMaxDlc);
  }
}

// A frame as a CAN FD controller hands it over: classic (fd false) or CAN FD (fd true, up to
// 64 bytes). What hal::CanPort carries. The secured swarm frames are CAN FD with 12 bytes
// (message_set.hpp); the receiver checks the kind and the length against the message table.
// For a classic frame `len` is its DLC as on the wire (0..15; 9..15 carry 8 bytes, as
// ISO 11898-1 says), so a classic frame passes through unchanged in both directions.
struct WireFrame {
  std::uint32_t id = 0;
  bool extended = true;
  bool fd = false;
  std::uint8_t len = 0;  // data bytes used (classic: the DLC)
  std::array<std::uint8_t, kMaxFdBytes> data{};

  constexpr WireFrame() = default;
  // A classic frame is a wire frame (implicit on purpose: every classic sender stays as it is).
  constexpr WireFrame(const Frame& f) : id(f.id), extended(f.extended), fd(false), len(f.dlc) {
    for (std::size_t i = 0; i < kMaxDlc; ++i) data[i] = f.data[i];
  }
  // The classic frame of a classic wire frame (meaningful when !fd).
  constexpr Frame classic() const {
    Frame f;
    f.id = id;
    f.dlc = len;
    f.extended = extended;
    copy_classic_bytes(data.data(), f.data);
    return f;
  }
  // Bytes on the wire: a classic DLC above 8 still carries 8.
  constexpr std::uint8_t bytes() const { return !fd && len > kMaxDlc ? kMaxDlc : len; }

  friend constexpr bool operator==(const WireFrame&, const WireFrame&) = default;
};

}  // namespace swarm::can
