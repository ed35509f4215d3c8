#pragma once
// Safety, the stage between the planner and the motion command: every velocity a planner
// wants leaves through this one filter, in a fixed order:
//
//   1. the speed limit (a slot far away asks for tens of m/s: gain times error);
//   2. DFRPSR only: gaps narrower than Safe_dist closed in the scan (obstacle_detection.hpp),
//      so that nothing below ever flies through one;
//   3. obstacle avoidance on the scan (avoidance.hpp) picks the direction, neighbours close by
//      counted as obstacles to its corridor;
//   4. the safety layer (safe_velocity.hpp): the velocity closest to avoidance's that can still
//      stop short of every obstacle (hard) and every neighbour (soft), solved at once;
//   5. the heading: along the velocity when moving, else the planner's.
//
// Memory between steps: the avoidance manoeuvre's side and dead end (AvoidState, 12 bytes).
#include "firmware/agent_config.hpp"
#include "firmware/avoidance.hpp"
#include "firmware/link.hpp"
#include "firmware/obstacle_detection.hpp"
#include "hal/localization.hpp"
#include "hal/motion.hpp"

namespace swarm::fw {

// What a planner asks of the filter.
struct VelocityRequest {
  Point velocity;                // world frame, any magnitude
  float heading_if_slow = 0.0f;  // the heading when hardly moving
  bool hold_heading = false;     // keep heading_if_slow always, unless avoidance turned it
  bool may_turn_back = false;    // avoidance may leave a dead end the way it came (the leader)
};

struct SafeCommand {
  hal::MotionSetpoint setpoint;
  bool avoiding = false;    // avoidance changed the velocity
  bool infeasible = false;  // no velocity kept every neighbour's constraint
};

class SafetyFilter {
 public:
  // `scan` is this step's scan; step 2 edits it. `self` is this agent's ID (not a neighbour).
  SafeCommand filter(const VelocityRequest& request, const hal::LocalizationFix& fix,
                     hal::RangeScan& scan, const Detection& detection,
                     const NeighbourView& neighbours, can::NodeId self, const AgentConfig& cfg);

  const AvoidState& avoid_state() const { return avoid_state_; }
  // An agent that knows nobody hears it (SwarmState::unheard) takes the whole of every
  // separation correction: the others cannot take their half of one they do not see.
  void take_whole_correction(bool on) { whole_correction_ = on; }

 private:
  AvoidState avoid_state_;
  bool whole_correction_ = false;
};

}  // namespace swarm::fw
