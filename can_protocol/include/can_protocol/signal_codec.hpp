#pragma once
// Table-driven packing of raw signal values into a frame, and back. Knows nothing of
// individual messages: every layout fact comes from message_set.hpp.
#include <array>
#include <cstdint>

#include "can_protocol/frame.hpp"
#include "can_protocol/message_set.hpp"
#include "can_protocol/status.hpp"

namespace swarm::can {

// Raw (integer) value of every signal of one message, CRC and counter included.
using RawSignals = std::array<std::int64_t, kMaxSignals>;

// Physical value -> raw, rejecting NaN and values outside the signal's range
// (angles marked `wraps` are reduced modulo their span first).
Status to_raw(const SignalSpec& s, float physical, std::int64_t& raw);
// Raw's integer type only picks the conversion: a raw value that fits in 32 bits gives the same
// float from std::int32_t as from std::int64_t (one instruction on a 32-bit FPU, not a call).
template <typename Raw>
constexpr float to_physical(const SignalSpec& s, Raw raw) {
  return static_cast<float>(raw) * s.scale_f() + s.offset_f();
}

// Checks every payload value, packs, sets counter and CRC. raw[kCrcSignal] is ignored.
Status pack(const MessageSpec& m, NodeId sender, std::uint8_t counter, const RawSignals& raw,
            Frame& out);

// find_spec_by_id() in one lookup by the identifier's type code instead of a walk over the
// set (every frame received is identified): the same spec or nullptr for every identifier.
const MessageSpec* spec_of_id(std::uint32_t id);

// Identifies, checks DLC, CRC and every signal's range; fills every raw value.
Status unpack(const Frame& f, const MessageSpec*& spec, RawSignals& raw);

// CRC of a frame as it would be sent (over the identifier and data bytes 1..7).
std::uint8_t frame_crc(std::uint32_t id, const std::array<std::uint8_t, kMaxDlc>& data);

}  // namespace swarm::can
