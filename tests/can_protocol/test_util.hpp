#pragma once
// Helpers shared by the can_protocol tests: forging frames with a valid CRC around raw
// signal values, and an independent (bit-serial, table-free) reference CRC.
#include <cstdint>
#include <vector>

#include "can_protocol/frame.hpp"
#include "can_protocol/message_set.hpp"
#include "can_protocol/signal_codec.hpp"

namespace swarm::can::test {

// CRC-8/SAE-J1850 written from the definition (polynomial division MSB first), independent
// of crc8.hpp: poly x^8+x^4+x^3+x^2+1, register preset 0xFF, result inverted.
inline std::uint8_t reference_crc8(const std::vector<std::uint8_t>& bytes) {
  unsigned reg = 0xFF;
  for (std::uint8_t b : bytes) {
    for (int i = 7; i >= 0; --i) {
      const unsigned in = (static_cast<unsigned>(b) >> i) & 1u;
      const unsigned top = (reg >> 7) & 1u;
      reg = (reg << 1) & 0xFFu;
      if ((top ^ in) != 0) reg ^= 0x1Du;
    }
  }
  return static_cast<std::uint8_t>(reg ^ 0xFFu);
}

// The protected bytes of a frame as PROTOCOL.md states them: identifier little-endian,
// then data bytes 1..7.
inline std::vector<std::uint8_t> protected_bytes(std::uint32_t id, const Frame& f) {
  std::vector<std::uint8_t> v;
  for (int i = 0; i < 4; ++i) v.push_back(static_cast<std::uint8_t>(id >> (8 * i)));
  for (int i = 1; i < 8; ++i) v.push_back(f.data[static_cast<std::size_t>(i)]);
  return v;
}

inline std::uint64_t word_of(const Frame& f) {
  std::uint64_t w = 0;
  for (int i = 0; i < 8; ++i)
    w |= static_cast<std::uint64_t>(f.data[static_cast<std::size_t>(i)]) << (8 * i);
  return w;
}

// An 8-byte extended frame with the given identifier and data word whose CRC byte is
// made valid for that identifier (whatever the word held in bits 0..7).
inline Frame forge(std::uint32_t id, std::uint64_t word) {
  Frame f;
  f.id = id;
  f.extended = true;
  f.dlc = 8;
  for (int i = 0; i < 8; ++i)
    f.data[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(word >> (8 * i));
  f.data[0] = reference_crc8(protected_bytes(id, f));
  return f;
}

// Places `raw` into the bits of signal `s` of `word`.
inline std::uint64_t put(std::uint64_t word, const SignalSpec& s, std::int64_t raw) {
  const std::uint64_t mask =
      s.length >= 64 ? ~std::uint64_t{0} : ((std::uint64_t{1} << s.length) - 1u);
  word &= ~(mask << s.start_bit);
  return word | ((static_cast<std::uint64_t>(raw) & mask) << s.start_bit);
}

// A data word holding raw_min of every payload signal (a valid frame of that message).
inline std::uint64_t minimal_word(const MessageSpec& m) {
  std::uint64_t w = 0;
  for (std::uint8_t i = 2; i < m.signal_count; ++i)
    w = put(w, m.signals[i], m.signals[i].raw_min());
  return w;
}

}  // namespace swarm::can::test
