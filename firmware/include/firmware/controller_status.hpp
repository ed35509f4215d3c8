#pragma once
// What the controller decided in its last step, for logs, tests and its own broadcast.
#include <cstdint>

#include "can_protocol/messages.hpp"
#include "firmware/agent_config.hpp"
#include "hal/motion.hpp"

namespace swarm::fw {

struct ControllerStatus {
  can::Mode mode = can::Mode::Standby;
  // Why it holds its failsafe state (mode Failsafe); None otherwise. can::FailsafeReason and
  // docs/ALGORITHM.md "Failsafe" say which state each reason holds.
  can::FailsafeReason failsafe = can::FailsafeReason::None;
  can::Role role = can::Role::Follower;
  can::Phase phase = can::Phase::Formation;  // swarm phase as this agent knows it
  std::uint8_t slot = 0;
  can::NodeId leader = 0;  // node followed: immediate leader (V) or temporary leader (queue)
  Point target;            // position aimed at (the last one, while target_valid is false)
  bool target_valid = false;
  bool avoiding = false;  // the avoidance layer changed the velocity this step
  hal::MotionSetpoint setpoint;
  std::uint8_t waypoint = 0;  // leader: index of the route point flown to
  bool route_done = false;
  std::uint8_t epoch = 0;  // reshape episode
};

}  // namespace swarm::fw
