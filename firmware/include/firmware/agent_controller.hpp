#pragma once
// One agent's complete controller. It owns all of its state (no globals, no heap), so any
// number of instances can live in one process; everything it senses or does goes through
// the HAL it is given. step() runs once per tick of the HAL clock:
//
//   every tick      receive and decode frames, read sensors, Navigation (Algorithm 1),
//                   formation control, motion setpoint
//   state period    AgentPose + AgentMotion          (10 Hz by default)
//   heartbeat period Heartbeat                        (1 Hz)
//   leader only     ObstacleReport, GapReport, ReshapeCommand at the state period while
//                   an obstacle is in range or a reshape holds
#include <array>
#include <cstdint>

#include "can_protocol/messages.hpp"
#include "firmware/agent_config.hpp"
#include "firmware/diagnostics.hpp"
#include "firmware/navigation.hpp"
#include "firmware/neighbour_table.hpp"
#include "firmware/obstacle_detection.hpp"
#include "firmware/rate_group.hpp"
#include "hal/hal.hpp"

namespace swarm::fw {

// What the controller decided in its last step, for logs and tests.
struct ControllerStatus {
  can::Mode mode = can::Mode::Standby;
  can::Role role = can::Role::Follower;
  std::uint8_t slot = 0;
  can::NodeId leader = 0;  // node followed (0: none, the swarm leader)
  Point target;            // slot position aimed at (followers), waypoint (leader)
  bool target_valid = false;
  hal::MotionSetpoint setpoint;
  std::uint8_t waypoint = 0;  // leader: index of the route point flown to
  bool route_done = false;
};

class AgentController {
 public:
  AgentController(const AgentConfig& config, hal::Hal hal);
  AgentController(const AgentController&) = delete;
  AgentController& operator=(const AgentController&) = delete;

  void step();

  const AgentConfig& config() const { return cfg_; }
  const Diagnostics& diagnostics() const { return diag_; }
  const ControllerStatus& status() const { return status_; }
  const Navigation& navigation() const { return nav_; }
  const NeighbourTable& neighbours() const { return table_; }
  const Detection& detection() const { return detection_; }

 private:
  struct Counters {  // rolling counter per message type we send
    std::uint8_t pose = 0, motion = 0, heartbeat = 0, obstacle = 0, gap = 0, reshape = 0;
  };

  void receive(hal::Tick now);
  void dispatch(const can::Message& m, hal::Tick now);
  void control(hal::Tick now);
  void fly_route(hal::Tick now);
  void fly_slot(hal::Tick now);
  void keep_separation(hal::Tick now, Point& v);
  void broadcast(hal::Tick now);
  template <typename M>
  void send(const M& message, std::uint8_t& counter);
  bool leader_pose(hal::Tick now, SwarmPose& out) const;
  Shape current_shape(hal::Tick now) const;
  float dt_s() const;

  AgentConfig cfg_;
  hal::Hal hal_;
  StepClock clock_;
  hal::Tick boot_tick_ = 0;
  Diagnostics diag_;
  ControllerStatus status_;
  NeighbourTable table_;
  Navigation nav_;
  hal::RangeScan scan_{};
  Detection detection_{};
  hal::LocalizationFix fix_{};
  Counters counters_;
  ReshapeDecision commanded_{};  // last ReshapeCommand from the leader (followers)
  std::uint8_t reshape_epoch_ = 0;
  bool had_reference_ = false;  // a leader state was ever available (followers)
};

}  // namespace swarm::fw
