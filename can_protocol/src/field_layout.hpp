#pragma once
// What reading a received frame needs of each message, laid out at compile time from the
// message set (the one source of truth): per signal the shift, mask, sign fill and raw range,
// in 40 bytes instead of the spec's hundred (the receive path reads every frame of every
// neighbour); and the message by its type code, so that finding it is one load instead of a
// walk over the set. unpack() (the raw values) and decode() (the typed message) both read the
// signals through field_value() and field_in_range() below.
#include <cstdint>
#include <limits>

#include "can_protocol/frame.hpp"
#include "can_protocol/message_set.hpp"
#include "can_protocol/status.hpp"

namespace swarm::can::layout {

constexpr std::uint64_t mask_of(std::uint8_t length) {
  return length >= 64 ? ~std::uint64_t{0} : ((std::uint64_t{1} << length) - 1u);
}

struct FieldLayout {
  std::uint64_t mask = 0;
  std::uint64_t sign_fill = 0;  // ORed in when the sign bit (`sign_bit`) is set; 0 unsigned
  std::uint64_t sign_bit = 0;
  std::int64_t raw_min = 0, raw_max = 0;
  std::uint8_t shift = 0;
  std::uint8_t length = 0;
};

struct MessageLayout {
  std::uint32_t id_base = 0;  // the identifier with sender 0
  std::uint8_t count = 0;
  FieldLayout fields[kMaxSignals]{};
};

constexpr FieldLayout field_layout(const SignalSpec& s) {
  FieldLayout f;
  f.mask = mask_of(s.length);
  f.shift = s.start_bit;
  f.length = s.length;
  if (s.is_signed && s.length < 64) {
    f.sign_bit = std::uint64_t{1} << (s.length - 1u);
    f.sign_fill = ~f.mask;
  }
  f.raw_min = s.raw_min();
  f.raw_max = s.raw_max();
  return f;
}

struct Layouts {
  MessageLayout message[kMessageCount]{};
  std::uint8_t by_type[256]{};  // type code -> index into message + 1; 0 for none
};

constexpr Layouts make_layouts() {
  Layouts l;
  for (std::size_t k = 0; k < kMessageCount; ++k) {
    const MessageSpec& m = kMessages[k];
    MessageLayout& ml = l.message[k];
    ml.id_base = m.id_for(0);
    ml.count = m.signal_count;
    for (std::uint8_t i = 0; i < m.signal_count && i < kMaxSignals; ++i)
      ml.fields[i] = field_layout(m.signals[i]);
    const std::uint8_t code = static_cast<std::uint8_t>(m.type);
    if (l.by_type[code] == 0) l.by_type[code] = static_cast<std::uint8_t>(k + 1u);
  }
  return l;
}

inline constexpr Layouts kLayouts = make_layouts();

// The index into kMessages of the message an identifier names, + 1; 0 for none.
constexpr std::uint8_t message_of_id(std::uint32_t id) {
  const std::uint8_t k = kLayouts.by_type[type_code_of(id)];
  return k != 0 && kLayouts.message[k - 1u].id_base == (id & ~kNodeIdMask) ? k : 0;
}

// The index into kMessages of message type `t` (a type the set has).
constexpr std::size_t index_of(MessageType t) {
  return kLayouts.by_type[static_cast<std::uint8_t>(t)] - 1u;
}

// unpack()'s checks before any signal is read (kind, identifier, DLC, CRC): the message's
// index into kMessages and the frame's 8 data bytes as one little-endian word.
Status identify(const Frame& f, std::size_t& index, std::uint64_t& word);

// A field whose raw range spans every value its bits can hold (as for most signals) needs no
// range check.
constexpr bool spans_field(const FieldLayout& s) {
  if ((s.mask >> 63u) != 0) return false;  // a 64-bit field: keep the check
  const std::int64_t lo = s.sign_bit != 0 ? -static_cast<std::int64_t>(s.sign_bit) : 0;
  const std::int64_t hi = s.sign_bit != 0 ? static_cast<std::int64_t>(s.sign_bit) - 1
                                          : static_cast<std::int64_t>(s.mask);
  return s.raw_min <= lo && s.raw_max >= hi;
}

// Signal I of message K from the frame's word, with its layout as constants (shifts and masks
// become immediates). A field whose values fit in 32 bits (every signal but a 32-bit unsigned
// one) is read and returned in 32 bits: the same value, but on a 32-bit core no 64-bit shifts,
// compares or int64-to-float library calls downstream.
template <std::size_t K, std::size_t I>
[[gnu::always_inline]] inline auto field_value(std::uint64_t word) {
  constexpr FieldLayout s = kLayouts.message[K].fields[I];
  if constexpr (s.length < 32 || (s.length == 32 && s.sign_bit != 0)) {
    std::uint32_t bits = 0;
    if constexpr (s.shift + s.length <= 32) {
      bits = static_cast<std::uint32_t>(word) >> s.shift;
    } else if constexpr (s.shift >= 32) {
      bits = static_cast<std::uint32_t>(word >> 32u) >> (s.shift - 32u);
    } else {
      bits = static_cast<std::uint32_t>(word >> s.shift);
    }
    constexpr auto mask = static_cast<std::uint32_t>(s.mask);
    bits &= mask;
    if constexpr (s.sign_bit != 0) {
      if ((bits & static_cast<std::uint32_t>(s.sign_bit)) != 0) bits |= ~mask;
    }
    return static_cast<std::int32_t>(bits);
  } else {
    std::uint64_t bits = (word >> s.shift) & s.mask;
    if constexpr (s.sign_bit != 0) {
      if ((bits & s.sign_bit) != 0) bits |= s.sign_fill;
    }
    return static_cast<std::int64_t>(bits);
  }
}

template <std::size_t K, std::size_t I, typename V>
[[gnu::always_inline]] inline bool field_in_range(V v) {
  constexpr FieldLayout s = kLayouts.message[K].fields[I];
  if constexpr (spans_field(s)) {
    return true;
  } else if constexpr (s.raw_min >= std::numeric_limits<V>::min() &&
                       s.raw_max <= std::numeric_limits<V>::max()) {
    return v >= static_cast<V>(s.raw_min) && v <= static_cast<V>(s.raw_max);
  } else {
    return static_cast<std::int64_t>(v) >= s.raw_min && static_cast<std::int64_t>(v) <= s.raw_max;
  }
}

}  // namespace swarm::can::layout
