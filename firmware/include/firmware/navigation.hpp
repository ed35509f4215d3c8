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
  // PSR may clear once CShape (`current`, this pass's) matches TShape (for the agents in
  // `counted`, when given: the episode's members; else every agent).
  void step(const Detection& detection, float own_heading_rad, const SwarmPose& leader,
            const Shape& current, const SlotTable& slots, const AgentConfig& cfg, bool decide,
            bool turn_back, const AgentSet* counted = nullptr);
  // The same pass without Turn-Back's check, so without CShape: for an agent that never ends
  // Turn-Back (a follower: the leader declares the formation regained), which would otherwise
  // locate every neighbour each step for a shape nobody reads.
  void step(const Detection& detection, float own_heading_rad, const SwarmPose& leader,
            const AgentConfig& cfg, bool decide);

  // TShape: the V's slots (`slots`) around the leader's pose of the last pass without an
  // obstacle. A pass keeps only what TShape is made of (pose, V, agent count); its points are
  // worked out when read, since only the leader's Turn-Back check reads them (a follower would
  // work out kMaxAgents points a step for nothing). `slots` must be the table of that pass:
  // the owner of the table calls settle_tshape() before it changes it (SwarmState).
  const Shape& tshape(const SlotTable& slots) {
    settle_tshape(slots);
    return tshape_;
  }
  // TShape's points from `slots` now, if a pass left them to be worked out.
  void settle_tshape(const SlotTable& slots);

  // A reshape decided elsewhere (the leader's ReshapeCommand): the follower's entry into
  // Reshape&Avoidance before its own sensor sees the obstacle.
  void adopt(const ReshapeDecision& decision);
  // The leader declared the formation regained: PSR <- false.
  void finish();

  bool obs_flag() const { return obs_flag_; }
  bool psr() const { return psr_; }
  const ReshapeDecision& decision() const { return decision_; }
  std::uint32_t reshape_count() const { return reshape_count_; }

 private:
  void turn_back_check(const Shape& current, const SlotTable& slots, const AgentConfig& cfg,
                       const AgentSet* counted);

  bool obs_flag_ = false;
  bool psr_ = false;
  ReshapeDecision decision_{};
  // What the last pass without an obstacle made TShape of (tshape()).
  SwarmPose tshape_leader_{};
  VShape tshape_v_{};
  std::uint8_t tshape_agents_ = 0;
  bool tshape_due_ = false;  // tshape_ not yet worked out from them
  Shape tshape_{};
  std::uint32_t reshape_count_ = 0;
};

}  // namespace swarm::fw
