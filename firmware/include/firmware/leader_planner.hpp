#pragma once
// The leader's planner (Algorithm 1 on the leader, where the Reshape&Avoidance decision is
// made and Turn-Back's registration runs): its route, the gap passage (gap_passage.hpp), the
// episodes and their phases (as calls to SwarmState, their only writer), the exit line and
// Turn-Back's registration, spread over steps. It returns the velocity it wants flown (the
// safety filter has the last word) and what the step's broadcast must announce.
//
// Memory between steps: the route (leg origin, waypoint index: 12 bytes), the gap passage
// (168 bytes), the registration's working set (Registration, O(kMaxAgents^2) floats: 38852
// bytes at kMaxAgents = 64), the agents it registered (kMaxAgents bytes) and two flags.
#include <array>
#include <cstdint>

#include "firmware/gap_passage.hpp"
#include "firmware/link.hpp"
#include "firmware/registration.hpp"
#include "firmware/safety_filter.hpp"
#include "firmware/swarm_state.hpp"

namespace swarm::fw {

// What the broadcast stage must start or stop announcing (broadcast.hpp).
struct Announcements {
  enum class Slots : std::uint8_t { Keep, Start, Stop };
  Slots slots = Slots::Keep;        // the SlotAssignment set of the table now in force
  bool formation_regained = false;  // "formation" to be said for a while
};

struct LeaderPlan {
  VelocityRequest request;
  Point target;  // the point aimed at, when target_valid
  bool target_valid = false;
  can::Mode mode = can::Mode::Formation;  // unless the safety filter avoids
  bool freeze_registered = false;         // Turn-Back started: its members are its agents
  std::uint8_t tables_rejected = 0;       // registration tables the slot table refused
  Announcements announce;
};

// The leader's route: waypoints flown at cruise speed, the V facing along each leg.
class Route {
 public:
  // The velocity to the current waypoint; `heading`: the leg's bearing (unchanged when the
  // route is done), `target`/`target_valid`: the waypoint flown to.
  Point velocity(const hal::LocalizationFix& fix, const AgentConfig& cfg, float& heading,
                 Point& target, bool& target_valid);
  std::uint8_t waypoint() const { return waypoint_; }
  bool done() const { return done_; }
  // A successor leader joins the mission where it is (every agent has the route): it flies to the
  // end of the route leg nearest to it (the leg from waypoint i-1 to i; before the first
  // waypoint, the point itself), so that it neither flies back nor skips a leg.
  void resume(const hal::LocalizationFix& fix, const AgentConfig& cfg);

 private:
  Point leg_origin_;  // where the current route leg began: its bearing orients the V
  bool leg_origin_known_ = false;
  std::uint8_t waypoint_ = 0;  // index of the route point flown to
  bool done_ = false;
};

class LeaderPlanner {
 public:
  // `detection` is this step's; the leader's gap memory corrects it (a gap found too narrow
  // stays so), and the safety filter and the broadcast read it corrected.
  LeaderPlan plan(const hal::LocalizationFix& fix, const hal::RangeScan& scan, Detection& detection,
                  const NeighbourView& others, const Membership& members, SwarmState& swarm,
                  const AgentConfig& cfg);

  // This agent has just become the leader (SwarmState::take_over_due): another epoch, the
  // route resumed from here, the V re-formed around it by Turn-Back's registration as soon
  // as every member's position is known and no obstacle is in view (an obstacle first:
  // Reshape&Avoidance decides, and the episode's Turn-Back re-forms it).
  void take_over(const hal::LocalizationFix& fix, SwarmState& swarm, const AgentConfig& cfg);

  const Route& route() const { return route_; }
  const GapPassage& passage() const { return passage_; }
  const Registration& registration() const { return registration_; }

 private:
  void start_episode(const hal::LocalizationFix& fix, const hal::RangeScan& scan,
                     const Detection& detection, SwarmState& swarm, const AgentConfig& cfg);
  void start_registration(const hal::LocalizationFix& fix, const NeighbourView& others,
                          const Membership& members, SwarmState& swarm, const AgentConfig& cfg,
                          LeaderPlan& out);
  void assign_slots(const RegistrationResult* r, SwarmState& swarm, const AgentConfig& cfg,
                    LeaderPlan& out);

  Route route_;
  GapPassage passage_;
  Registration registration_;
  bool registering_ = false;
  bool re_form_ = false;                              // a take-over's registration still to start
  bool registration_started_ = false;                 // start() ran this step: anneal from the next
  std::array<can::NodeId, kMaxAgents> registered_{};  // agent of each registered point
};

}  // namespace swarm::fw
