#pragma once
// A secured frame (issue 12): the classic 8-byte swarm frame followed by its freshness and MAC,
// as AUTOSAR SecOC profile 1 lays them out (8-bit truncated freshness value, 24-bit truncated
// AES-128-CMAC), on CAN FD with 12 data bytes (DLC 9):
//
//   bytes 0..7   the classic frame's data, unchanged (CRC-8, counter, signals: message_set.hpp)
//   byte  8      freshness value, low 8 bits (freshness.hpp)
//   bytes 9..11  the first 3 bytes of AES-128-CMAC(key, authenticated data)
//
// The authenticated data is one AES block, so a tag costs one block encryption:
//
//   29-bit identifier (4 bytes, little-endian, top bits 0) | data bytes 0..7 | full 32-bit
//   freshness value (big-endian, as SecOC)
//
// The identifier binds the sender and the message type, the full freshness value the time.
// A 24-bit tag gives a blind forgery a 2^-24 chance per attempt; receivers count MAC failures
// per claimed sender (a node under attack sees them), which is SecOC's reasoning for
// profile 1 on CAN. No heap; everything fixed-size.
#include <array>
#include <cstdint>

#include "can_protocol/cmac.hpp"
#include "can_protocol/frame.hpp"
#include "can_protocol/freshness.hpp"
#include "can_protocol/identifier.hpp"
#include "can_protocol/message_set.hpp"

namespace swarm::can {

// The layout is the message table's (message_set.hpp: kFreshnessSignalSpec, kMacSignalSpec).
inline constexpr std::uint8_t kSecuredDataBytes = kSecuredFrameBytes;
inline constexpr std::uint8_t kSecuredFreshnessByte = kFreshnessSignalSpec.start_bit / 8;
inline constexpr std::uint8_t kSecuredMacByte = kMacSignalSpec.start_bit / 8;
inline constexpr std::uint8_t kSecuredMacBytes = kMacSignalSpec.length / 8;
static_assert(kFreshnessSignalSpec.length == kTruncatedFreshnessBits, "8-bit truncated FV");
static_assert(kSecuredMacByte + kSecuredMacBytes == kSecuredDataBytes, "layout adds up");

struct SecuredFrame {
  std::uint32_t id = 0;  // 29-bit extended identifier, as the classic frame's
  std::array<std::uint8_t, kSecuredDataBytes> data{};

  friend constexpr bool operator==(const SecuredFrame&, const SecuredFrame&) = default;
};

// The authenticated block of a classic frame under a full freshness value.
AesBlock authenticated_block(const Frame& classic, std::uint32_t full_freshness);

// Appends freshness and tag to a classic 8-byte frame.
SecuredFrame secure(const Cmac& mac, const Frame& classic, std::uint32_t full_freshness);

enum class Authenticity : std::uint8_t {
  Authentic,    // fresh and the tag verified: the receiver has recorded the freshness value
  Stale,        // not newer than the last accepted value (replay, duplicate)
  OutOfWindow,  // the sender's tick is too far from ours (replay of an old frame, or no sync)
  BadMac,       // tag mismatch: forged, corrupted, or another key
};

constexpr const char* to_string(Authenticity a) {
  switch (a) {
    case Authenticity::Authentic:
      return "authentic";
    case Authenticity::Stale:
      return "stale";
    case Authenticity::OutOfWindow:
      return "out_of_window";
    case Authenticity::BadMac:
      return "bad_mac";
  }
  return "?";
}

// Checks freshness, then the tag; on success records the freshness value in `fresh` and
// returns the classic frame in `classic`. On any failure `fresh` is unchanged, so a frame
// that does not verify cannot move the receiver's window (no forced resynchronisation).
Authenticity authenticate(const Cmac& mac, const SecuredFrame& frame, std::uint32_t own_tick,
                          FreshnessReceiver& fresh, Frame& classic);

}  // namespace swarm::can
