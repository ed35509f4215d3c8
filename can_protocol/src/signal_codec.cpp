#include "can_protocol/signal_codec.hpp"

#include <utility>

#include "can_protocol/crc8.hpp"
#include "field_layout.hpp"

namespace swarm::can {
using layout::field_in_range;
using layout::field_value;
using layout::kLayouts;
using layout::mask_of;
using layout::message_of_id;
namespace {

// Written out byte by byte, so that the compiler sees one little-endian 8-byte load (the
// loop form stayed eight loads, shifts and ORs at -O2; unpack() runs for every frame heard).
std::uint64_t load_le(const std::array<std::uint8_t, kMaxDlc>& d) {
  static_assert(kMaxDlc == 8);
  return static_cast<std::uint64_t>(d[0]) | static_cast<std::uint64_t>(d[1]) << 8u |
         static_cast<std::uint64_t>(d[2]) << 16u | static_cast<std::uint64_t>(d[3]) << 24u |
         static_cast<std::uint64_t>(d[4]) << 32u | static_cast<std::uint64_t>(d[5]) << 40u |
         static_cast<std::uint64_t>(d[6]) << 48u | static_cast<std::uint64_t>(d[7]) << 56u;
}

void store_le(std::uint64_t v, std::array<std::uint8_t, kMaxDlc>& d) {
  for (std::size_t i = 0; i < kMaxDlc; ++i) d[i] = static_cast<std::uint8_t>(v >> (8u * i));
}

bool raw_in_range(const SignalSpec& s, std::int64_t raw) {
  return raw >= s.raw_min() && raw <= s.raw_max();
}

// The lookup by type code finds what find_spec_by_id() finds: the first message whose
// identifier with sender 0 matches. (With reserved bits, or bits above the 29, set, neither
// finds one: id_base has them clear; tests/can_protocol checks spec_of_id on such identifiers.)
constexpr bool layouts_agree() {
  for (std::uint32_t code = 0; code < 256; ++code) {
    for (std::uint32_t priority = 0; priority < 8; ++priority) {
      const std::uint32_t id = (priority << kPriorityShift) | (code << kTypeShift);
      const MessageSpec* want = find_spec_by_id(id);
      const std::uint8_t k = message_of_id(id);
      const MessageSpec* got = k != 0 ? &kMessages[k - 1u] : nullptr;
      if (want != got) return false;
    }
  }
  for (const MessageSpec& m : kMessages)
    if (m.signal_count > kMaxSignals) return false;
  return true;
}
static_assert(layouts_agree(), "unpack's layout table disagrees with the message set");

// Message K's raw values: unpack() picks the message's instance from kUnpackers.
template <std::size_t K, std::size_t... I>
Status unpack_fields(std::uint64_t word, RawSignals& raw, std::index_sequence<I...>) {
  if (!(field_in_range<K, I>(field_value<K, I>(word)) && ...)) return Status::OutOfRange;
  RawSignals r{};
  ((r[I] = field_value<K, I>(word)), ...);
  raw = r;
  return Status::Ok;
}

template <std::size_t K>
Status unpack_message(std::uint64_t word, RawSignals& raw) {
  return unpack_fields<K>(word, raw, std::make_index_sequence<kLayouts.message[K].count>{});
}

using Unpacker = Status (*)(std::uint64_t, RawSignals&);
template <std::size_t... K>
constexpr std::array<Unpacker, sizeof...(K)> make_unpackers(std::index_sequence<K...>) {
  return {&unpack_message<K>...};
}
constexpr std::array<Unpacker, kMessageCount> kUnpackers =
    make_unpackers(std::make_index_sequence<kMessageCount>{});

// Round half away from zero: ours, so host and target agree bit for bit.
std::int64_t round_to_int(float v) {
  return v >= 0.0f ? static_cast<std::int64_t>(v + 0.5f) : -static_cast<std::int64_t>(-v + 0.5f);
}

}  // namespace

Status to_raw(const SignalSpec& s, float physical, std::int64_t& raw) {
  if (!(physical == physical)) return Status::OutOfRange;  // NaN
  if (s.wraps) {
    // Reduce into [min, min + span) where span is the full raw range times scale.
    const float span = static_cast<float>(mask_of(s.length) + 1u) * s.scale_f();
    if (!(physical > -1.0e6f && physical < 1.0e6f)) return Status::OutOfRange;
    while (physical < s.min_f()) physical += span;
    while (physical >= s.min_f() + span) physical -= span;
    std::int64_t r = round_to_int((physical - s.offset_f()) / s.scale_f());
    if (r > s.raw_max()) r -= static_cast<std::int64_t>(mask_of(s.length) + 1u);  // rounded to +180
    raw = r;
    return Status::Ok;
  }
  if (physical < s.min_f() || physical > s.max_f()) return Status::OutOfRange;
  const std::int64_t r = round_to_int((physical - s.offset_f()) / s.scale_f());
  if (!raw_in_range(s, r)) return Status::OutOfRange;
  raw = r;
  return Status::Ok;
}

// The identifier's four bytes (little-endian) and data bytes 1 to 7, as three runs of lookups
// that do not wait for each other (the receive path checks every frame of every neighbour),
// joined through kZeros7 and kZeros4: the register the whole sequence leaves, by linearity
// (crc8.hpp), the same value as crc8_update over the eleven bytes in a row.
std::uint8_t frame_crc(std::uint32_t id, const std::array<std::uint8_t, kMaxDlc>& data) {
  static_assert(kMaxDlc == 8);
  static constexpr std::array<std::uint8_t, 256> kZeros7 = make_crc8_zeros_table(7);
  static constexpr std::array<std::uint8_t, 256> kZeros4 = make_crc8_zeros_table(4);
  const auto& t = kCrc8Table;
  std::uint8_t a = kCrc8Init;
  a = t[static_cast<std::uint8_t>(a ^ id)];
  a = t[static_cast<std::uint8_t>(a ^ (id >> 8))];
  a = t[static_cast<std::uint8_t>(a ^ (id >> 16))];
  a = t[static_cast<std::uint8_t>(a ^ (id >> 24))];
  std::uint8_t b = t[data[1]];
  b = t[static_cast<std::uint8_t>(b ^ data[2])];
  b = t[static_cast<std::uint8_t>(b ^ data[3])];
  std::uint8_t c = t[data[4]];
  c = t[static_cast<std::uint8_t>(c ^ data[5])];
  c = t[static_cast<std::uint8_t>(c ^ data[6])];
  c = t[static_cast<std::uint8_t>(c ^ data[7])];
  return static_cast<std::uint8_t>(kZeros7[a] ^ kZeros4[b] ^ c ^ kCrc8FinalXor);
}

Status pack(const MessageSpec& m, NodeId sender, std::uint8_t counter, const RawSignals& raw,
            Frame& out) {
  if (sender > kMaxNodeId) return Status::BadNodeId;
  if (m.signal_count > kMaxSignals) return Status::OutOfRange;
  std::uint64_t word = 0;
  for (std::uint8_t i = 0; i < m.signal_count; ++i) {
    const SignalSpec& s = m.signals[i];
    std::int64_t v = raw[i];
    if (i == kCrcSignal) continue;
    if (i == kCounterSignal) v = counter & 0x0F;
    if (!raw_in_range(s, v)) return Status::OutOfRange;
    word |= (static_cast<std::uint64_t>(v) & mask_of(s.length)) << s.start_bit;
  }
  Frame f;
  f.id = m.id_for(sender);
  f.extended = true;
  f.dlc = kDlc;
  store_le(word, f.data);
  f.data[0] = frame_crc(f.id, f.data);
  out = f;
  return Status::Ok;
}

const MessageSpec* spec_of_id(std::uint32_t id) {
  const std::uint8_t k = message_of_id(id);
  return k != 0 ? &kMessages[k - 1u] : nullptr;
}

Status layout::identify(const Frame& f, std::size_t& index, std::uint64_t& word) {
  if (!f.extended) return Status::NotExtended;
  if ((f.id & ~kExtendedIdMask) != 0) return Status::UnknownId;
  if (!reserved_bits_clear(f.id)) return Status::ReservedBits;
  const std::uint8_t k = message_of_id(f.id);
  if (k == 0) return Status::UnknownId;
  if (f.dlc != kDlc) return Status::WrongDlc;
  if (f.data[0] != frame_crc(f.id, f.data)) return Status::BadCrc;
  index = k - 1u;
  word = load_le(f.data);
  return Status::Ok;
}

Status unpack(const Frame& f, const MessageSpec*& spec, RawSignals& raw) {
  spec = nullptr;
  std::size_t k = 0;
  std::uint64_t word = 0;
  Status st = layout::identify(f, k, word);
  if (st != Status::Ok) return st;
  st = kUnpackers[k](word, raw);
  if (st == Status::Ok) spec = &kMessages[k];
  return st;
}

}  // namespace swarm::can
