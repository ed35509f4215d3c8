#pragma once
#include <cstdint>

namespace swarm::can {

// Why a frame was not encoded or not accepted. Receivers count each kind.
enum class Status : std::uint8_t {
  Ok = 0,
  NotExtended,   // an 11-bit frame: not ours
  UnknownId,     // no message type with this identifier (type or priority bits wrong)
  ReservedBits,  // reserved identifier bits set
  WrongDlc,      // not exactly 8 data bytes
  BadCrc,        // checksum mismatch: corrupted, or sent under another identifier
  OutOfRange,    // a value outside its signal's stated range
  BadNodeId,     // sender ID not allowed for this message
};
inline constexpr std::uint8_t kStatusCount = 8;

constexpr const char* to_string(Status s) {
  switch (s) {
    case Status::Ok:
      return "ok";
    case Status::NotExtended:
      return "not_extended";
    case Status::UnknownId:
      return "unknown_id";
    case Status::ReservedBits:
      return "reserved_bits";
    case Status::WrongDlc:
      return "wrong_dlc";
    case Status::BadCrc:
      return "bad_crc";
    case Status::OutOfRange:
      return "out_of_range";
    case Status::BadNodeId:
      return "bad_node_id";
  }
  return "?";
}

}  // namespace swarm::can
