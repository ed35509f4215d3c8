#pragma once
// A follower's planner: its V slot behind its immediate leader, its place in the queue behind
// its temporary leader, and its Turn-Back slot, as the swarm's phase asks. It returns the
// velocity it wants flown (the safety filter has the last word), the point aimed at and the
// agent followed; without any reference it says so (the controller hovers).
//
// Memory between steps: whether a leader state was ever available, whether this passage is
// behind it (and the passage it was judged in) and the temporary leader's path in the queue
// (QueueTrail, 40 points: 324 bytes), and the queue's progress (StuckInQueue, 16 bytes); 348
// bytes.
#include <array>
#include <cstdint>

#include "firmware/link.hpp"
#include "firmware/safety_filter.hpp"
#include "firmware/swarm_state.hpp"

namespace swarm::fw {

// The path a follower's temporary leader has flown in the queue (its broadcast positions, one
// every 1/16 of the queue spacing), so that the follower flies the path one spacing behind it
// rather than cut its turns: aiming one spacing behind it along its velocity puts the aim
// point inside the turn, and down a queue of N the cuts add up (two gaps in a row, the second
// on the other side: the fourth in the queue hit the first wall's edge).
struct QueueTrail {
  static constexpr std::size_t kPoints = 40;  // 2.5 spacings of path
  std::array<Point, kPoints> p{};
  std::uint8_t head = 0;   // index of the newest point
  std::uint8_t count = 0;  // points stored
  can::NodeId of = 0;      // the temporary leader it is the path of
  std::uint8_t epoch = 0;
};

// A follower stuck in the queue behind a crashed vehicle (docs/ALGORITHM.md "Stuck behind a
// wreck"): once a member has left the swarm (Membership::left(), which counts departures and
// never goes down: one that came back still counts) and the leader is through (its Turn-Back
// assignment in force), a follower still in the queue, not yet out of the passage, that has not
// moved kProgressM from where it was for kAfterSteps control steps leaves the queue for the rest
// of the episode. It flies its own Turn-Back slot instead (its V slot should the leader go back
// to Reshape), as the sense & avoid baseline flies its slot, with the leader's wider search (a
// dead end may be left the way it came, and is remembered), until it is out of the passage and
// turns back as any other; the next episode it queues again. Only with the leader through: with
// the leader boxed in, followers leaving the queue lost scene 201.
struct StuckInQueue {
  static constexpr std::uint16_t kAfterSteps = 250;  // 5 s at 50 Hz
  static constexpr float kProgressM = 2.0f;
  Point anchor;             // where it last made progress
  std::uint16_t steps = 0;  // steps since then, in the queue
  bool out = false;         // left the queue in this episode
  std::uint8_t epoch = 0;   // the episode `out` is of
};

struct FollowerPlan {
  bool ok = false;  // false: no reference at all (mode: Standby before one, Failsafe after)
  VelocityRequest request;
  Point target;            // the point aimed at (when ok)
  can::NodeId leader = 0;  // followed: immediate leader (V) or temporary leader (queue)
  can::Mode mode = can::Mode::Formation;  // unless the safety filter avoids
};

class FollowerPlanner {
 public:
  FollowerPlan plan(const hal::LocalizationFix& fix, const Detection& detection,
                    const NeighbourView& others, const Membership& members, SwarmState& swarm,
                    const AgentConfig& cfg);

  // What one way of flying gives: the velocity towards its target, or nothing.
  struct Aim {
    bool ok = false;
    Point velocity;
    float heading_rad = 0.0f;
    Point target;
    can::NodeId leader = 0;  // the agent followed
  };

 private:
  Aim fly_v_slot(const hal::LocalizationFix& fix, const NeighbourView& others,
                 const SwarmState& swarm, const AgentConfig& cfg) const;
  Aim fly_queue(const hal::LocalizationFix& fix, const NeighbourView& others,
                const Membership& members, const SwarmState& swarm, const AgentConfig& cfg);
  Aim fly_turn_back_slot(const hal::LocalizationFix& fix, const NeighbourView& others,
                         const SwarmState& swarm, const AgentConfig& cfg) const;
  bool trail_point(const NeighbourState& tl, const AgentConfig& cfg, Point& aim, Point& tangent);

  bool had_reference_ = false;         // a leader state was ever available
  bool emerged_ = false;               // out of this passage once, in Turn-Back
  std::uint32_t emerged_passage_ = 0;  // the passage (SwarmState::passage) emerged_ is of
  QueueTrail trail_;                   // the temporary leader's path (in the queue)
  StuckInQueue stuck_;                 // the queue's progress behind a crashed vehicle
};

}  // namespace swarm::fw
