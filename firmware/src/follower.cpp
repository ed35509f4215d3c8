// A follower: its V slot behind its immediate leader, its place in the queue behind its
// temporary leader, and its Turn-Back slot, as the swarm's phase asks.
#include "firmware/agent_controller.hpp"
#include "firmware/body_frame.hpp"
#include "firmware/fmath.hpp"
#include "firmware/formation.hpp"
#include "firmware/queue.hpp"

namespace swarm::fw {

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
  // Never through a gap narrower than Safe_dist, in any case: avoidance sees it closed.
  if (dfrpsr) close_narrow_gaps(scan_, detection_, cfg_.safe_dist_m);
  finish_velocity(now, v, heading);
  if (status_.avoiding) mode = dfrpsr ? can::Mode::Avoidance : can::Mode::SenseAvoid;
  status_.mode = mode;
}

// The V: the slot around the swarm leader's broadcast pose, with its velocity as
// feed-forward and a proportional pull onto the slot. Referencing every slot to the one
// leader keeps a long leg string-stable: errors do not travel down the leg through 100 ms
// broadcasts, as they do when each agent chases the one ahead. The agent reports as its leader
// the one ahead of it on the leg (the paper's immediate leader: d21, d31, d42, ...). Without
// the swarm leader's state it falls back to one spacing behind the agent ahead. With the
// chained reference (the paper's leader-follower V) that is the slot, whenever the agent
// ahead is heard.
bool AgentController::fly_v_slot(hal::Tick now, Point& v, float& heading) {
  const std::uint8_t slot = slots_.slot_of(cfg_.id);
  const can::NodeId ahead = slots_.agent_of(immediate_leader_slot(slot));
  NeighbourState ref;
  Offset offset = slot_offset(slot, cfg_.v);
  if (chained_reference(slot, now, ref)) {
    offset = offset_from_immediate_leader(slot, cfg_.v);
  } else if (!neighbour(1, now, ref)) {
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
  // An agent that is not a member (silent past its timeout) has left the queue: follow the one
  // ahead of it instead (the predecessor rule), back to the leader at most.
  const std::uint8_t slot = queue_slots_.slot_of(cfg_.id);
  const std::uint8_t tl_slot = temporary_leader(
      slot, nav_.decision().merge, cfg_.agent_count,
      [this](std::uint8_t s) { return members_.member(queue_slots_.agent_of(s)); });
  const can::NodeId tl = queue_slots_.agent_of(tl_slot);
  NeighbourState ref;
  if (tl == 0 || !neighbour(tl, now, ref)) return fly_v_slot(now, v, heading);
  status_.leader = tl;
  if (trail_.of != tl || trail_.epoch != epoch_) {
    trail_ = QueueTrail{};
    trail_.of = tl;
    trail_.epoch = epoch_;
  }
  const float speed = fm::hypot(ref.velocity.x, ref.velocity.y);
  Point aim, tangent;
  if (trail_point(ref, aim, tangent)) {
    // On its path one spacing back, moving along the path at its speed.
    NeighbourState on_path = ref;
    on_path.velocity = {tangent.x * speed, tangent.y * speed};
    return track(aim, on_path, v, heading);
  }
  // Not yet a spacing of path (the episode has just begun): behind it along its velocity.
  const Point dir = speed > 0.3f ? Point{ref.velocity.x / speed, ref.velocity.y / speed}
                                 : Point{fm::cos(ref.heading_rad), fm::sin(ref.heading_rad)};
  return track({ref.position.x - dir.x * cfg_.queue_spacing_m,
                ref.position.y - dir.y * cfg_.queue_spacing_m},
               ref, v, heading);
}

// Adds the temporary leader's position to its path when it has moved on by a sixteenth of
// the spacing, then walks the path back from it by one spacing: the point there and the
// path's direction at it. False while the path is shorter than that.
bool AgentController::trail_point(const NeighbourState& tl, Point& aim, Point& tangent) {
  constexpr std::size_t n = QueueTrail::kPoints;
  const float step = cfg_.queue_spacing_m / 16.0f;
  const Point last = trail_.p[trail_.head];
  if (trail_.count == 0 || fm::hypot(tl.position.x - last.x, tl.position.y - last.y) >= step) {
    trail_.head = static_cast<std::uint8_t>(trail_.count == 0 ? 0u : (trail_.head + 1u) % n);
    trail_.p[trail_.head] = tl.position;
    if (trail_.count < n) ++trail_.count;
  }
  float left = cfg_.queue_spacing_m;
  Point from = tl.position;
  for (std::size_t k = 0; k < trail_.count; ++k) {
    const Point to = trail_.p[(trail_.head + n - k) % n];
    const float d = fm::hypot(to.x - from.x, to.y - from.y);
    if (d >= left && d > 1.0e-6f) {
      tangent = {(from.x - to.x) / d, (from.y - to.y) / d};
      aim = {from.x - tangent.x * left, from.y - tangent.y * left};
      return true;
    }
    left -= d;
    from = to;
  }
  return false;
}

// Turn-Back: straight to the slot the registration gave us, relative to the swarm leader
// (the shortest path), with the leader's velocity as feed-forward.
// With the chained reference, the assigned slot is one spacing behind the agent the
// registration put in the slot ahead on the leg, and that agent is the one reported.
bool AgentController::fly_turn_back_slot(hal::Tick now, Point& v, float& heading) {
  const std::uint8_t slot = slots_.slot_of(cfg_.id);
  NeighbourState ref;
  if (chained_reference(slot, now, ref)) {
    status_.leader = slots_.agent_of(immediate_leader_slot(slot));
    const Point o = BodyToWorld(ref.heading_rad)(offset_from_immediate_leader(slot, cfg_.v));
    return track({ref.position.x + o.x, ref.position.y + o.y}, ref, v, heading);
  }
  if (!neighbour(1, now, ref)) return false;
  status_.leader = 1;
  const Point o = BodyToWorld(ref.heading_rad)(slot_offset(slot, cfg_.v));
  return track({ref.position.x + o.x, ref.position.y + o.y}, ref, v, heading);
}

// The chained V's reference: the state of the agent one slot ahead on the leg, when the
// scenario asks for it, that agent is not the swarm leader (slots 2 and 3 are the same either
// way) and its state is fresh. False: use the swarm leader.
bool AgentController::chained_reference(std::uint8_t slot, hal::Tick now,
                                        NeighbourState& ref) const {
  if (cfg_.v.reference != SlotReference::Chained || slot <= 3) return false;
  const can::NodeId ahead = slots_.agent_of(immediate_leader_slot(slot));
  return ahead != 0 && ahead != cfg_.id && neighbour(ahead, now, ref);
}

}  // namespace swarm::fw
