#pragma once
// One agent's complete controller. It owns all of its state (no globals, no heap), so any
// number of instances can live in one process; everything it senses or does goes through
// the HAL it is given. step() runs once per tick of the HAL clock, as a one-way pipeline of
// stages, each a type of its own that takes this step's values and returns its result
// (docs/ARCHITECTURE.md has the picture):
//
//   link       receive and decode frames: neighbour table, sequence checks, membership; the
//              leader's words to the swarm state                               (link.hpp)
//   sense      the fix (FixFilter) and the range scan, each read once           (sense.hpp)
//   detect     Obstacle_Detection (Algorithm 2) on the scan          (obstacle_detection.hpp)
//   plan       the leader: route, gap passage, episodes, Turn-Back registration
//              (leader_planner.hpp); a follower: V slot, queue place or Turn-Back slot
//              (follower_planner.hpp). Both run Navigation (Algorithm 1) on the swarm state
//   safety     speed limit, narrow gaps closed, avoidance, separation: one filter in a fixed
//              order                                                    (safety_filter.hpp)
//   command    the motion setpoint, sent once, here
//   broadcast  AgentPose/AgentMotion/Heartbeat, the leader's reports and SlotAssignments,
//              rate-decimated with the node ID as phase                      (broadcast.hpp)
//
// The swarm state (swarm_state.hpp) is the only writer of the phase, the epoch, the slot
// tables and the leader's identity; this agent's role is "my ID is its leader()".
//
// Swarm phases (the leader's ReshapeCommand carries them; docs/ALGORITHM.md):
//   Formation -> Reshape (obstacles ahead: gap -> queue, else avoidance) -> TurnBack (every
//   agent past the exit line: registration, fresh slots) -> Formation (CShape == TShape).
#include <cstdint>

#include "firmware/agent_config.hpp"
#include "firmware/broadcast.hpp"
#include "firmware/controller_status.hpp"
#include "firmware/diagnostics.hpp"
#include "firmware/follower_planner.hpp"
#include "firmware/gap_passage.hpp"
#include "firmware/leader_planner.hpp"
#include "firmware/link.hpp"
#include "firmware/obstacle_detection.hpp"
#include "firmware/rate_group.hpp"
#include "firmware/safety_filter.hpp"
#include "firmware/sense.hpp"
#include "firmware/swarm_state.hpp"
#include "hal/hal.hpp"

namespace swarm::fw {

class AgentController {
 public:
  // security: the swarm key's frame security (frame_security.hpp), owned by the caller and
  // kept alive as long as the controller; nullptr runs without a key (classic frames, as a
  // scenario without [security]). The key stays out of AgentConfig on purpose: the config is
  // traced, hashed and announced, the key never is.
  AgentController(const AgentConfig& config, hal::Hal hal, FrameSecurity* security = nullptr);
  AgentController(const AgentController&) = delete;
  AgentController& operator=(const AgentController&) = delete;

  void step();

  const AgentConfig& config() const { return cfg_; }
  const Diagnostics& diagnostics() const { return diag_; }
  const ControllerStatus& status() const { return status_; }
  const Navigation& navigation() const { return swarm_.navigation(); }
  const NeighbourTable& neighbours() const { return link_.neighbours(); }
  const Membership& membership() const { return link_.membership(); }
  const Detection& detection() const { return detection_; }
  const SlotTable& slots() const { return swarm_.slots(); }
  const GapTrack& gap() const { return leader_.passage().gap(); }
  const NarrowGapMemory& narrow_gaps() const { return leader_.passage().narrow_gaps(); }
  const ExitLine& exit_line() const { return leader_.passage().exit_line(); }
  const Registration& registration() const { return leader_.registration(); }
  // The frame security given at construction (nullptr without a key).
  const FrameSecurity* security() const { return security_; }

 private:
  // The plan and safety stages of one step with a valid fix; returns what the broadcast
  // must announce.
  void elect(hal::Tick now);
  // No other agent heard within state_stale_after_ticks, after one was, unless this agent is
  // the last survivor (docs/ALGORITHM.md "Failsafe": the bus silent).
  bool bus_silent(hal::Tick now);
  // The failsafe state every reason holds with a fix: brake to a hover where we are, through
  // the safety filter (neighbours where they were last heard, obstacles from our own scan).
  void hold(const SensorFrame& in, const NeighbourView& others, can::FailsafeReason reason);
  void count_failsafe(can::FailsafeReason before);
  Announcements lead(const SensorFrame& in, const NeighbourView& others);
  void follow(const SensorFrame& in, const NeighbourView& others);
  void fly(const SensorFrame& in, const NeighbourView& others, const VelocityRequest& request,
           can::Mode planned);
  float dt_s() const { return static_cast<float>(hal_.clock.tick_period_us()) * 1.0e-6f; }
  // Keyed frames opened as authentic so far (0 without a key).
  std::uint32_t authentic_frames() const {
    return security_ == nullptr
               ? 0u
               : security_->counters().opened[static_cast<std::size_t>(OpenResult::Authentic)];
  }

  AgentConfig cfg_;
  hal::Hal hal_;
  FrameSecurity* security_;
  StepClock clock_;
  hal::Tick boot_tick_ = 0;
  bool heard_swarm_ = false;         // some other agent was heard once (we are in a swarm)
  std::uint32_t trouble_count_ = 0;  // frames rejected plus ours refused, at trouble_tick_
  hal::Tick trouble_tick_ = 0;       // the last step that count grew (from boot: none yet)
  bool had_fix_ = false;  // the localization was valid once (before: Standby, not Failsafe)
  std::uint32_t step_authentic_frames_ = 0;  // opened this step (registration_share)
  Diagnostics diag_;
  ControllerStatus status_;  // written by step() only, from the stages' results

  // The stages, in the order of a step; each keeps its own memory between steps.
  Link link_;
  Sense sense_;
  SwarmState swarm_;
  ReportedPassages reported_;  // follower: the passages of this episode (gap_passage.hpp)
  std::uint8_t reported_epoch_ = 0;
  Detection detection_{};  // this step's (kept off the stack: 776 bytes at 64 agents)
  LeaderPlanner leader_;
  FollowerPlanner follower_;
  SafetyFilter safety_;
  Broadcast broadcast_{security_};
};

}  // namespace swarm::fw
