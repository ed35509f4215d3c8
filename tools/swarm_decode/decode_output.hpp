#pragma once
// swarm_decode's view of one candump record: the codec's verdict and the text / JSON
// it prints for it. Physical values are computed in double from the raw value and printed
// exactly (raw x scale + offset has as many decimals as the scale and offset have).
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>

#include "can_protocol/message_set.hpp"
#include "can_protocol/signal_codec.hpp"
#include "candump_format.hpp"

namespace swarm::tools {

struct DecodeResult {
  // "ok", a swarm::can::Status name, or "can_fd" / "remote_frame" / "error_frame" for
  // frames that are not classic data frames.
  std::string status;
  const swarm::can::MessageSpec* spec = nullptr;  // set when status == "ok"
  swarm::can::RawSignals raw{};
  // A secured message (message_set.hpp) in its 12-byte CAN FD frame: the block of bytes 0..7
  // is decoded as above, and these are its freshness byte and its MAC bytes (as the DBC reads
  // them: little-endian).
  bool secured_fd = false;
  std::int64_t freshness = 0;
  std::int64_t mac = 0;
  // What the MAC check said (LogDecoder): "" for a message that carries no MAC (Sync),
  // with --key "none" for a secured message sent in its classic 8-byte form (no MAC),
  // "unverified" for a secured CAN FD frame without a key,
  // else a fw-independent swarm::can::Authenticity name ("authentic", "bad_mac", ...).
  std::string auth;
};

DecodeResult decode_record(const CandumpRecord& rec);

// Decimal digits after the point in the shortest text of `v` (0.01 -> 2, 0.087890625 -> 9).
int decimals_of(double v);

// raw x scale + offset, exactly, without trailing zeros ("12.34", "-180", "0.439453125").
std::string physical_text(const swarm::can::SignalSpec& s, std::int64_t raw);

// The value name of an enumerated signal, or nullptr.
const char* value_name(const swarm::can::SignalSpec& s, std::int64_t raw);

// The frame token of a record as candump prints it ("0C800001#...", "123##1AABB", ...).
std::string record_frame_text(const CandumpRecord& rec);

// One human-readable line (no newline).
std::string human_line(const CandumpRecord& rec, const DecodeResult& r);

// One JSON object; `line_no` is the 1-based line of the log.
nlohmann::ordered_json json_record(const CandumpRecord& rec, const DecodeResult& r,
                                   std::size_t line_no);

}  // namespace swarm::tools
