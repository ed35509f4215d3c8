#pragma once
// The paper's top-level routine (Algorithm 1, "Navigation"), run by every agent each control
// tick: ObsFlag from Obstacle_Detection; on an obstacle, Reshape&Avoidance and PSR <- true;
// otherwise update TShape; update CShape; while PSR, Turn-Back towards TShape.
//
// Navigation holds the routine's flags and shapes and makes Algorithm 3's decision; what the
// decision makes each agent fly (gap passage, queue, avoidance, Turn-Back registration) is
// the controller's (agent_controller.hpp). On followers the decision is the leader's, adopted
// from its ReshapeCommand, so the swarm acts on one decision.
#include <cstdint>

#include "can_protocol/message_set.hpp"
#include "firmware/agent_config.hpp"
#include "firmware/obstacle_detection.hpp"
#include "firmware/shape.hpp"
#include "firmware/slot_table.hpp"

namespace swarm::fw {

// Algorithm 3's decision.
struct ReshapeDecision {
  can::ReshapeCase reshape_case = can::ReshapeCase::None;
  can::Merge merge = can::Merge::None;
  float heading_rad = 0.0f;  // heading to fly through the gap (case Gap)
};

// |ObsAng| below this counts as "neither negative nor positive": the leader is aligned.
inline constexpr float kAlignedObsAngRad = 1.0f * 0.0174532925f;

ReshapeDecision reshape_and_avoidance(const Detection& d, float own_heading_rad, float safe_dist_m);

struct SwarmPose {
  Point leader_position;
  float leader_heading_rad = 0.0f;
  bool known = false;
};

class Navigation {
 public:
  void reset() { *this = Navigation{}; }

  // One pass of Algorithm 1's loop body. `decide`: this agent makes the Reshape&Avoidance
  // decision from its own detection (the leader); `turn_back`: Turn-Back has its slots and
  // PSR may clear once CShape matches TShape (for the agents in `counted`, when given: the
  // episode's members; else every agent).
  void step(const Detection& detection, float own_heading_rad, const SwarmPose& leader,
            const Shape& current, const SlotTable& slots, const AgentConfig& cfg, bool decide,
            bool turn_back, const AgentSet* counted = nullptr);

  // A reshape decided elsewhere (the leader's ReshapeCommand): the follower's entry into
  // Reshape&Avoidance before its own sensor sees the obstacle.
  void adopt(const ReshapeDecision& decision);
  // The leader declared the formation regained: PSR <- false.
  void finish();

  bool obs_flag() const { return obs_flag_; }
  bool psr() const { return psr_; }
  const ReshapeDecision& decision() const { return decision_; }
  const Shape& tshape() const { return tshape_; }
  const Shape& cshape() const { return cshape_; }
  std::uint32_t reshape_count() const { return reshape_count_; }

 private:
  void update_tshape(const SwarmPose& leader, const SlotTable& slots, const AgentConfig& cfg);
  void turn_back_check(const AgentConfig& cfg, const AgentSet* counted);

  bool obs_flag_ = false;
  bool psr_ = false;
  ReshapeDecision decision_{};
  Shape tshape_{};
  Shape cshape_{};
  std::uint32_t reshape_count_ = 0;
};

}  // namespace swarm::fw
