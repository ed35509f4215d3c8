#pragma once
// One agent's frame security (issue 12): it seals the frames the agent sends and opens the
// frames it receives, for the messages the message table marks Protection::Secured
// (can_protocol/message_set.hpp; layout and MAC in secured_frame.hpp, docs/PROTOCOL.md
// "Threat model").
//
//   seal(classic frame, tick)  -> the CAN FD frame to send (or the classic frame unchanged
//                                 for an E2E-only message such as Sync)
//   open(received frame, tick) -> the authenticated 8-byte block, for can::decode(), or a
//                                 counted rejection reason
//
// It holds the swarm key's schedule (AES-128 round keys and CMAC subkeys, not the key bytes),
// one freshness sender per secured message type and one freshness receiver per sender and
// secured message type (kMaxAgents senders; fixed capacity, no heap). A frame that does not
// verify changes no state, so an attacker can neither pre-empt a sender's next value nor force
// a resynchronisation. It also detects ID conflicts: a frame carrying our own node ID that we
// did not send.
#include <array>
#include <cstddef>
#include <cstdint>

#include "can_protocol/aes128.hpp"
#include "can_protocol/cmac.hpp"
#include "can_protocol/frame.hpp"
#include "can_protocol/freshness.hpp"
#include "can_protocol/identifier.hpp"
#include "can_protocol/message_set.hpp"
#include "can_protocol/secured_frame.hpp"
#include "firmware/capacities.hpp"

namespace swarm::fw {

// Number of message types the table secures, and a type's index among them.
constexpr std::size_t secured_message_count() {
  std::size_t n = 0;
  for (const can::MessageSpec& m : can::kMessages) n += m.secured() ? 1u : 0u;
  return n;
}
inline constexpr std::size_t kSecuredMessageCount = secured_message_count();
constexpr int secured_index(can::MessageType type) {
  int i = 0;
  for (const can::MessageSpec& m : can::kMessages) {
    if (m.type == type) return m.secured() ? i : -1;
    if (m.secured()) ++i;
  }
  return -1;
}

// secured_index() of every message, by its place in the table (what open() looks up per frame).
constexpr std::array<int, can::kMessageCount> make_secured_indices() {
  std::array<int, can::kMessageCount> out{};
  for (std::size_t k = 0; k < can::kMessageCount; ++k)
    out[k] = secured_index(can::kMessages[k].type);
  return out;
}
inline constexpr std::array<int, can::kMessageCount> kSecuredIndices = make_secured_indices();

enum class SealResult : std::uint8_t {
  Secured,         // `out` is the 12-byte CAN FD frame
  Unsecured,       // an E2E-only message: `out` is the classic frame unchanged
  UnknownMessage,  // not a message of the table (identifier, reserved bits): nothing to send
  WrongLength,     // not an extended 8-byte classic frame
  NotOwnId,        // the frame's sender is not this node
  Exhausted,       // every freshness index of this tick and type used: frame not sent, counted
};
inline constexpr std::size_t kSealResultCount = 6;

enum class OpenResult : std::uint8_t {
  Authentic,       // secured, fresh, MAC verified: `classic` holds the 8-byte block
  Unsecured,       // an E2E-only message in its classic frame: `classic` holds it
  UnknownMessage,  // 11-bit identifier, remote or unknown identifier, reserved bits set
  WrongFormat,     // classic frame of a secured message (a downgrade) or CAN FD of an E2E one
  WrongLength,     // the right kind of frame with the wrong number of bytes
  UnknownSender,   // sender outside 1..agent_count for a secured message
  OwnEcho,         // exactly a frame this node sealed (a loopback echo): ignore, not a conflict
  IdConflict,      // our own node ID, not a frame we sent: the ID-conflict state is raised
  OutOfWindow,     // the sender's tick is further than kMaxTickSkew from ours
  Stale,           // freshness value not newer than the last accepted one: replay, duplicate
  BadMac,          // tag mismatch: forged, corrupted, or another key
};
inline constexpr std::size_t kOpenResultCount = 11;

const char* to_string(SealResult r);
const char* to_string(OpenResult r);

struct FrameSecurityCounters {
  std::array<std::uint32_t, kSealResultCount> sealed{};  // per SealResult
  std::array<std::uint32_t, kOpenResultCount> opened{};  // per OpenResult
  // IdConflict frames split by their tag: one that verifies under our key comes from a keyed
  // node using our ID (a configuration error) or replays our own frame; one that does not is
  // a forgery claiming our ID.
  std::uint32_t id_conflict_keyed = 0;
  std::uint32_t id_conflict_forged = 0;

  std::uint32_t rejected() const {
    std::uint32_t n = 0;
    for (std::size_t i = static_cast<std::size_t>(OpenResult::UnknownMessage); i < kOpenResultCount;
         ++i) {
      if (i != static_cast<std::size_t>(OpenResult::OwnEcho)) n += opened[i];
    }
    return n;
  }
};

// What a node reports of its frame security (diagnostics, metrics.json, a hosted node's
// answer to the simulator): the counters and the ID-conflict state, never key material.
struct FrameSecurityReport {
  FrameSecurityCounters counters{};
  bool id_conflict = false;
  std::uint32_t last_id_conflict_tick = 0;
};

class FrameSecurity {
 public:
  // Frames remembered as sent: an echo older than this many secured frames counts as a
  // conflict (a SocketCAN loopback echo arrives within the same step).
  static constexpr std::size_t kEchoMemory = 16;

  // own_id: this node (1..agent_count); agent_count: senders accepted (1..kMaxAgents,
  // clamped to it).
  FrameSecurity(const can::AesKey& key, can::NodeId own_id, std::uint8_t agent_count);

  SealResult seal(const can::Frame& classic, std::uint32_t tick, can::WireFrame& out);
  OpenResult open(const can::WireFrame& in, std::uint32_t tick, can::Frame& classic);

  const FrameSecurityCounters& counters() const { return report_.counters; }
  // Raised by the first IdConflict frame and held (a duplicate ID is a configuration fault:
  // it does not heal by itself); the tick of the latest one.
  bool id_conflict() const { return report_.id_conflict; }
  std::uint32_t last_id_conflict_tick() const { return report_.last_id_conflict_tick; }
  const FrameSecurityReport& report() const { return report_; }

 private:
  SealResult count(SealResult r) {
    ++report_.counters.sealed[static_cast<std::size_t>(r)];
    return r;
  }
  OpenResult count(OpenResult r) {
    ++report_.counters.opened[static_cast<std::size_t>(r)];
    return r;
  }
  OpenResult own_id_frame(const can::WireFrame& in, std::uint32_t tick);

  can::Cmac mac_;
  can::NodeId own_id_;
  std::uint8_t agent_count_;
  std::array<can::FreshnessSender, kSecuredMessageCount> send_{};
  // The latest frames sealed, to tell a loopback echo from another node using our ID.
  std::array<can::SecuredFrame, kEchoMemory> sent_{};
  std::size_t sent_count_ = 0;
  std::array<std::array<can::FreshnessReceiver, kSecuredMessageCount>, kMaxAgents> receive_{};
  FrameSecurityReport report_{};
};

}  // namespace swarm::fw
