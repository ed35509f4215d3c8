#pragma once
// The 29-bit identifier layout (docs/PROTOCOL.md):
//
//   bits 28..26  priority (0 wins arbitration)     fixed per message type
//   bits 25..18  message type                       MessageType
//   bits 17..7   reserved, always 0                 nonzero -> rejected
//   bits  6..0   sender node ID                     0 = lockstep master, 1.. = agents
//
// Masking with kTypeMask strips the sender, so one DBC entry per message type
// describes the frames of every node.
#include <cstdint>

namespace swarm::can {

using NodeId = std::uint8_t;

inline constexpr std::uint32_t kNodeIdBits = 7;
inline constexpr std::uint32_t kNodeIdMask = (1u << kNodeIdBits) - 1u;
inline constexpr std::uint32_t kReservedShift = 7;
inline constexpr std::uint32_t kReservedMask = ((1u << 11) - 1u) << kReservedShift;
inline constexpr std::uint32_t kTypeShift = 18;
inline constexpr std::uint32_t kTypeMask = 0xFFu << kTypeShift;
inline constexpr std::uint32_t kPriorityShift = 26;
inline constexpr std::uint32_t kPriorityMask = 0x7u << kPriorityShift;
inline constexpr std::uint32_t kExtendedIdMask = (1u << 29) - 1u;

inline constexpr NodeId kMasterNodeId = 0;  // the lockstep simulator (SYNC sender)
inline constexpr NodeId kMaxNodeId = static_cast<NodeId>(kNodeIdMask);

enum class MessageType : std::uint8_t {
  Sync = 0x01,
  ReshapeCommand = 0x10,
  ObstacleReport = 0x11,
  GapReport = 0x12,
  SlotAssignment = 0x13,
  AgentPose = 0x20,
  AgentMotion = 0x21,
  Heartbeat = 0x30,
};

constexpr std::uint32_t make_id(std::uint8_t priority, MessageType type, NodeId sender) {
  return (static_cast<std::uint32_t>(priority & 0x7u) << kPriorityShift) |
         (static_cast<std::uint32_t>(type) << kTypeShift) |
         (static_cast<std::uint32_t>(sender) & kNodeIdMask);
}

constexpr NodeId sender_of(std::uint32_t id) {
  return static_cast<NodeId>(id & kNodeIdMask);
}
constexpr std::uint8_t type_code_of(std::uint32_t id) {
  return static_cast<std::uint8_t>((id & kTypeMask) >> kTypeShift);
}
constexpr std::uint8_t priority_of(std::uint32_t id) {
  return static_cast<std::uint8_t>((id & kPriorityMask) >> kPriorityShift);
}
constexpr bool reserved_bits_clear(std::uint32_t id) {
  return (id & kReservedMask) == 0;
}

}  // namespace swarm::can
