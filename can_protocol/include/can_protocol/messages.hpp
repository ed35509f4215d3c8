#pragma once
// Typed views of the message set, in the units the firmware works in. Field order,
// ranges and resolutions are those of message_set.hpp (and docs/PROTOCOL.md).
#include <cstdint>

#include "can_protocol/frame.hpp"
#include "can_protocol/message_set.hpp"
#include "can_protocol/status.hpp"

namespace swarm::can {

struct Sync {
  std::uint32_t tick = 0;
  std::uint8_t step_ms = 20;
};
struct ReshapeCommand {
  std::uint8_t epoch = 0;
  ReshapeCase reshape_case = ReshapeCase::None;
  Merge merge = Merge::None;
  Phase phase = Phase::Formation;
  float spacing_m = 0.0f;
  float heading_deg = 0.0f;
};
struct ObstacleReport {
  std::uint8_t count = 0;
  float distance_m = 0.0f;
  float left_edge_deg = 0.0f;
  float right_edge_deg = 0.0f;
  float obs_angle_deg = 0.0f;
};
struct GapReport {
  float centre_x_m = 0.0f;
  float centre_y_m = 0.0f;
  float width_m = 0.0f;
};
struct SlotAssignment {
  std::uint8_t epoch = 0;
  NodeId agent = 1;
  std::uint8_t slot = 1;
  std::uint8_t agent_count = 1;
};
struct AgentPose {
  float x_m = 0.0f;
  float y_m = 0.0f;
  float heading_deg = 0.0f;
};
struct AgentMotion {
  float vx_mps = 0.0f;
  float vy_mps = 0.0f;
  Mode mode = Mode::Standby;
  Role role = Role::Follower;
  NodeId leader = 0;
  std::uint8_t slot = 0;
};
struct Heartbeat {
  std::uint32_t uptime_s = 0;
  std::uint8_t health = 0;
  Mode mode = Mode::Standby;
  std::uint8_t rejected = 0;
  FailsafeReason failsafe = FailsafeReason::None;
  // Whom this node's election names leader: a leader learns from it who hears it (a follower
  // of the queue names its predecessor in AgentMotion, not the leader).
  NodeId leader = 0;
};

// Any decoded message: the header every frame carries, and its typed body.
struct Message {
  MessageType type = MessageType::Heartbeat;
  NodeId sender = 0;
  std::uint8_t counter = 0;
  union {
    Sync sync;
    ReshapeCommand reshape;
    ObstacleReport obstacle;
    GapReport gap;
    SlotAssignment slot;
    AgentPose pose;
    AgentMotion motion;
    Heartbeat heartbeat;
  };
  Message() : heartbeat{} {}
};

Status encode(const Sync& m, NodeId sender, std::uint8_t counter, Frame& out);
Status encode(const ReshapeCommand& m, NodeId sender, std::uint8_t counter, Frame& out);
Status encode(const ObstacleReport& m, NodeId sender, std::uint8_t counter, Frame& out);
Status encode(const GapReport& m, NodeId sender, std::uint8_t counter, Frame& out);
Status encode(const SlotAssignment& m, NodeId sender, std::uint8_t counter, Frame& out);
Status encode(const AgentPose& m, NodeId sender, std::uint8_t counter, Frame& out);
Status encode(const AgentMotion& m, NodeId sender, std::uint8_t counter, Frame& out);
Status encode(const Heartbeat& m, NodeId sender, std::uint8_t counter, Frame& out);

// Checks identifier, DLC, CRC and every range; on Ok, `out` holds the message.
Status decode(const Frame& f, Message& out);

}  // namespace swarm::can
