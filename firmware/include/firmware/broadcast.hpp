#pragma once
// Broadcast, the last stage of a step: what this agent tells the swarm, decimated from the one
// tick counter with its node ID as phase (rate_group.hpp), so the agents' frames spread over
// the ticks of a period:
//
//   every tick        the leader's SlotAssignment set, a few frames per tick, while one is due
//   state period      AgentPose + AgentMotion; the leader adds, with obstacles ahead,
//                     ObstacleReport and GapReport, and its ReshapeCommand while an episode
//                     lasts and for a while after it
//   heartbeat period  Heartbeat
//
// Memory between steps: a rolling counter per message type (7 bytes), the SlotAssignment
// frames still to send and the next agent's (2 bytes), the state periods "formation" is still
// to be said (2 bytes).
#include <cstdint>

#include "firmware/agent_config.hpp"
#include "firmware/controller_status.hpp"
#include "firmware/diagnostics.hpp"
#include "firmware/frame_security.hpp"
#include "firmware/gap_passage.hpp"
#include "firmware/leader_planner.hpp"
#include "firmware/obstacle_detection.hpp"
#include "firmware/swarm_state.hpp"
#include "hal/can_port.hpp"
#include "hal/clock.hpp"
#include "hal/localization.hpp"

namespace swarm::fw {

// What one step's broadcast reports.
struct BroadcastInputs {
  hal::Tick now;
  hal::Tick boot;
  std::uint32_t tick_period_us;
  const hal::LocalizationFix& fix;
  bool scan_valid;
  const ControllerStatus& status;
  const Detection& detection;  // as the leader's planner corrected it
  const GapTrack& gap;         // the leader's latched gap
  const SwarmState& swarm;
  Announcements announce;  // from this step's leader plan (Keep/none on other steps)
};

class Broadcast {
 public:
  // security: the swarm key's frame security (nullptr: no key, classic frames as they are).
  explicit Broadcast(FrameSecurity* security) : security_(security) {}

  // With a key every Secured message goes sealed (FrameSecurity::seal: CAN FD, freshness and
  // MAC); a frame that cannot be sealed is not sent and is counted (diag.tx_unsealed).
  void send(hal::CanPort& can, const BroadcastInputs& in, const AgentConfig& cfg,
            Diagnostics& diag);

 private:
  struct Counters {  // rolling counter per message type we send
    std::uint8_t pose = 0, motion = 0, heartbeat = 0, obstacle = 0, gap = 0, reshape = 0, slot = 0;
  };
  template <typename M>
  bool send_one(hal::CanPort& can, const M& message, std::uint8_t& counter, can::NodeId self,
                Diagnostics& diag);
  void send_slot_assignments(hal::CanPort& can, const SwarmState& swarm, const AgentConfig& cfg,
                             Diagnostics& diag);

  FrameSecurity* security_;
  hal::Tick now_ = 0;  // the tick of the send() in progress: the freshness value's time
  Counters counters_;
  std::uint8_t assignment_frames_left_ = 0;  // SlotAssignment frames still to send
  std::uint8_t assignment_cursor_ = 0;
  std::uint16_t formation_announce_ = 0;  // state periods we keep telling "formation"
};

}  // namespace swarm::fw
