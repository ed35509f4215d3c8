#include "can_protocol/signal_codec.hpp"

#include "can_protocol/crc8.hpp"

namespace swarm::can {
namespace {

constexpr std::uint64_t mask_of(std::uint8_t length) {
  return length >= 64 ? ~std::uint64_t{0} : ((std::uint64_t{1} << length) - 1u);
}

std::uint64_t load_le(const std::array<std::uint8_t, kMaxDlc>& d) {
  std::uint64_t v = 0;
  for (std::size_t i = 0; i < kMaxDlc; ++i) v |= static_cast<std::uint64_t>(d[i]) << (8u * i);
  return v;
}

void store_le(std::uint64_t v, std::array<std::uint8_t, kMaxDlc>& d) {
  for (std::size_t i = 0; i < kMaxDlc; ++i) d[i] = static_cast<std::uint8_t>(v >> (8u * i));
}

std::int64_t extract(std::uint64_t word, const SignalSpec& s) {
  const std::uint64_t bits = (word >> s.start_bit) & mask_of(s.length);
  if (s.is_signed && s.length < 64 && (bits >> (s.length - 1u)) != 0) {
    return static_cast<std::int64_t>(bits | ~mask_of(s.length));  // sign-extend
  }
  return static_cast<std::int64_t>(bits);
}

bool raw_in_range(const SignalSpec& s, std::int64_t raw) {
  return raw >= s.raw_min() && raw <= s.raw_max();
}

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

std::uint8_t frame_crc(std::uint32_t id, const std::array<std::uint8_t, kMaxDlc>& data) {
  const std::uint8_t id_bytes[4] = {
      static_cast<std::uint8_t>(id), static_cast<std::uint8_t>(id >> 8),
      static_cast<std::uint8_t>(id >> 16), static_cast<std::uint8_t>(id >> 24)};
  std::uint8_t crc = crc8_update(kCrc8Init, id_bytes, sizeof id_bytes);
  crc = crc8_update(crc, data.data() + 1, kMaxDlc - 1u);
  return static_cast<std::uint8_t>(crc ^ kCrc8FinalXor);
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

Status unpack(const Frame& f, const MessageSpec*& spec, RawSignals& raw) {
  spec = nullptr;
  if (!f.extended) return Status::NotExtended;
  if ((f.id & ~kExtendedIdMask) != 0) return Status::UnknownId;
  if (!reserved_bits_clear(f.id)) return Status::ReservedBits;
  const MessageSpec* m = find_spec_by_id(f.id);
  if (m == nullptr) return Status::UnknownId;
  if (f.dlc != kDlc) return Status::WrongDlc;
  if (f.data[0] != frame_crc(f.id, f.data)) return Status::BadCrc;
  const std::uint64_t word = load_le(f.data);
  RawSignals r{};
  for (std::uint8_t i = 0; i < m->signal_count; ++i) {
    r[i] = extract(word, m->signals[i]);
    if (!raw_in_range(m->signals[i], r[i])) return Status::OutOfRange;
  }
  spec = m;
  raw = r;
  return Status::Ok;
}

}  // namespace swarm::can
