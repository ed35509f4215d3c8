// A follower: its V slot behind its immediate leader, its place in the queue behind its
// temporary leader, and its Turn-Back slot, as the swarm's phase asks.
#include "firmware/agent_controller.hpp"
#include "firmware/body_frame.hpp"
#include "firmware/fmath.hpp"
#include "firmware/formation.hpp"
#include "firmware/queue.hpp"

namespace swarm::fw {
namespace {}  // namespace

void AgentController::follow(hal::Tick now) {
  status_.role = can::Role::Follower;
  SwarmPose leader;
  leader_pose(now, leader);
  nav_.step(detection_, fix_.heading_rad, leader, current_shape(now), slots_, cfg_, false, false);

  Point v{0.0f, 0.0f};
  float heading = fix_.heading_rad;
  bool ok = false;
  can::Mode mode = can::Mode::Formation;
  const bool dfrpsr = cfg_.algorithm == Algorithm::Dfrpsr;
  const bool queue = dfrpsr && phase_ != can::Phase::Formation &&
                     nav_.decision().reshape_case == can::ReshapeCase::Gap;
  // In a gap episode an agent turns back once it is out of the passage: past the exit end of
  // the gap (the leader's GapReport follows the gap to its far end) by the exit margin, along
  // the way the leader went on; in the avoidance cases at once.
  const bool gap_episode = nav_.decision().reshape_case == can::ReshapeCase::Gap;
  bool emerged = !gap_episode;
  if (gap_episode && has_gap_centre_ && leader.known) {
    const float ax = leader.leader_position.x - gap_centre_.x;
    const float ay = leader.leader_position.y - gap_centre_.y;
    const float len = fm::hypot(ax, ay);
    const float along =
        len > 1.0e-3f ? ((fix_.x_m - gap_centre_.x) * ax + (fix_.y_m - gap_centre_.y) * ay) / len
                      : -1.0f;
    emerged = len > 2.0f * cfg_.exit_margin_m && along > cfg_.exit_margin_m;
  }
  // Once out, out for the rest of the episode: an agent that avoidance or a neighbour moves
  // back over the exit line must not fall back to chasing its temporary leader.
  if (gap_episode && emerged && phase_ == can::Phase::TurnBack && assignment_applied_) {
    emerged_ = true;
  }
  emerged = emerged || (gap_episode && emerged_);
  if (dfrpsr && phase_ == can::Phase::TurnBack && assignment_applied_ && emerged) {
    ok = fly_turn_back_slot(now, v, heading);
    mode = can::Mode::TurnBack;
  } else if (queue) {
    ok = fly_queue(now, v, heading);
    mode = status_.target_valid && fm::hypot(status_.target.x - fix_.x_m,
                                             status_.target.y - fix_.y_m) < cfg_.queue_arrived_m
               ? can::Mode::Queue
               : can::Mode::Reshape;
  } else {
    ok = fly_v_slot(now, v, heading);
    if (dfrpsr && phase_ != can::Phase::Formation) mode = can::Mode::Reshape;
  }
  if (!ok) {
    // No reference at all: before the first leader broadcast we are waiting (Standby); after
    // it, lost (Failsafe). Either way hover in place.
    if (had_reference_) ++diag_.leader_lost;
    status_.mode = had_reference_ ? can::Mode::Failsafe : can::Mode::Standby;
    status_.leader = 0;
    status_.target_valid = false;
    status_.setpoint = {0.0f, 0.0f, fix_.heading_rad};
    hal_.motion.command(status_.setpoint);
    return;
  }
  had_reference_ = true;
  finish_velocity(now, v, heading);
  if (status_.avoiding) mode = dfrpsr ? can::Mode::Avoidance : can::Mode::SenseAvoid;
  status_.mode = mode;
}

// The V: the slot around the swarm leader's broadcast pose, with its velocity as
// feed-forward and a proportional pull onto the slot. Referencing every slot to the one
// leader keeps a long leg string-stable: errors do not travel down the leg through 100 ms
// broadcasts, as they do when each agent chases the one ahead. The agent reports as its leader
// the one ahead of it on the leg (the paper's immediate leader: d21, d31, d42, ...). Without
// the swarm leader's state it falls back to one spacing behind the agent ahead.
bool AgentController::fly_v_slot(hal::Tick now, Point& v, float& heading) {
  const std::uint8_t slot = slots_.slot_of(cfg_.id);
  const can::NodeId ahead = slots_.agent_of(immediate_leader_slot(slot));
  NeighbourState ref;
  Offset offset = slot_offset(slot, cfg_.v);
  if (!neighbour(1, now, ref)) {
    offset = offset_from_immediate_leader(slot, cfg_.v);
    if (ahead == 1 || !neighbour(ahead, now, ref)) return false;
  }
  status_.leader = ahead;
  const Point o = BodyToWorld(ref.heading_rad)(offset);
  return track({ref.position.x + o.x, ref.position.y + o.y}, ref, v, heading);
}

// Every follower mode ends here: fly to `target`, which moves with `ref`, with its velocity as
// feed-forward and a proportional pull on the remaining error.
bool AgentController::track(Point target, const NeighbourState& ref, Point& v, float& heading) {
  status_.target = target;
  status_.target_valid = true;
  v = {ref.velocity.x + cfg_.slot_gain_per_s * (target.x - fix_.x_m),
       ref.velocity.y + cfg_.slot_gain_per_s * (target.y - fix_.y_m)};
  heading = ref.heading_rad;
  return true;
}

// The queue: queue spacing behind the temporary leader, along its direction of travel, so
// the queue traces the leader's path through the gap. The protocol is the paper's, on slot
// numbers (equal to IDs until a Turn-Back has reassigned the slots).
bool AgentController::fly_queue(hal::Tick now, Point& v, float& heading) {
  // Slots as they were when the episode began: the queue keeps its order while the agents
  // that have come out already fly to their assigned slots.
  const std::uint8_t slot = queue_slots_.slot_of(cfg_.id);
  const can::NodeId tl =
      queue_slots_.agent_of(temporary_leader(slot, nav_.decision().merge, cfg_.agent_count));
  NeighbourState ref;
  if (tl == 0 || !neighbour(tl, now, ref)) return fly_v_slot(now, v, heading);
  status_.leader = tl;
  const float speed = fm::hypot(ref.velocity.x, ref.velocity.y);
  const Point dir = speed > 0.3f ? Point{ref.velocity.x / speed, ref.velocity.y / speed}
                                 : Point{fm::cos(ref.heading_rad), fm::sin(ref.heading_rad)};
  return track({ref.position.x - dir.x * cfg_.queue_spacing_m,
                ref.position.y - dir.y * cfg_.queue_spacing_m},
               ref, v, heading);
}

// Turn-Back: straight to the slot the registration gave us, relative to the swarm leader
// (the shortest path), with the leader's velocity as feed-forward.
bool AgentController::fly_turn_back_slot(hal::Tick now, Point& v, float& heading) {
  NeighbourState ref;
  if (!neighbour(1, now, ref)) return false;
  status_.leader = 1;
  const Point o = BodyToWorld(ref.heading_rad)(slot_offset(slots_.slot_of(cfg_.id), cfg_.v));
  return track({ref.position.x + o.x, ref.position.y + o.y}, ref, v, heading);
}

}  // namespace swarm::fw
