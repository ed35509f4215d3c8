// A follower: its V slot behind its immediate leader, its place in the queue behind its
// temporary leader, and its Turn-Back slot, as the swarm's phase asks.
#include "firmware/follower_planner.hpp"

#include "firmware/body_frame.hpp"
#include "firmware/fmath.hpp"
#include "firmware/formation.hpp"
#include "firmware/queue.hpp"

namespace swarm::fw {
namespace {

using Aim = FollowerPlanner::Aim;

// Every follower mode ends here: fly to `target`, which moves with `ref`, with its velocity as
// feed-forward and a proportional pull on the remaining error; `followed` is reported.
Aim track(Point target, const NeighbourState& ref, can::NodeId followed,
          const hal::LocalizationFix& fix, const AgentConfig& cfg) {
  return {true,
          {ref.velocity.x + cfg.slot_gain_per_s * (target.x - fix.x_m),
           ref.velocity.y + cfg.slot_gain_per_s * (target.y - fix.y_m)},
          ref.heading_rad,
          target,
          followed};
}

// A slot `offset` from `ref` (in its body frame).
Aim around(const NeighbourState& ref, Offset offset, can::NodeId followed,
           const hal::LocalizationFix& fix, const AgentConfig& cfg) {
  const Point o = BodyToWorld(ref.heading_rad)(offset);
  return track({ref.position.x + o.x, ref.position.y + o.y}, ref, followed, fix, cfg);
}

// The chained V's reference: the state of the agent one slot ahead on the leg, when the
// scenario asks for it, that agent is not the swarm leader (slots 2 and 3 are the same either
// way) and its state is fresh. False: use the swarm leader.
bool chained_reference(std::uint8_t slot, const NeighbourView& others, const SlotTable& slots,
                       const AgentConfig& cfg, NeighbourState& ref) {
  if (cfg.v.reference != SlotReference::Chained || slot <= 3) return false;
  const can::NodeId ahead = slots.agent_of(immediate_leader_slot(slot));
  return ahead != 0 && ahead != cfg.id && others.state(ahead, ref);
}

}  // namespace

FollowerPlan FollowerPlanner::plan(const hal::LocalizationFix& fix, const Detection& detection,
                                   const NeighbourView& others, const Membership& members,
                                   SwarmState& swarm, const AgentConfig& cfg) {
  SwarmPose leader;
  NeighbourState ls;
  if (others.state(swarm.leader(), ls)) {
    leader = {ls.position, ls.heading_rad, true};
  } else {
    leader.known = false;
  }
  swarm.navigate(detection, fix.heading_rad, leader, cfg);
  if (emerged_passage_ != swarm.passage()) {  // another passage: not out of it yet
    emerged_passage_ = swarm.passage();
    emerged_ = false;
  }

  FollowerPlan out;
  Aim aim;
  can::Mode mode = can::Mode::Formation;
  const bool dfrpsr = cfg.algorithm == Algorithm::Dfrpsr;
  const can::Phase phase = swarm.phase();
  const bool queue = dfrpsr && phase != can::Phase::Formation &&
                     swarm.decision().reshape_case == can::ReshapeCase::Gap;
  // In a gap episode an agent turns back once it is out of the passage: past the exit end of
  // the gap (the leader's GapReport follows the gap to its far end) by the exit margin, along
  // the way the leader went on; in the avoidance cases at once.
  const bool gap_episode = swarm.decision().reshape_case == can::ReshapeCase::Gap;
  bool emerged = !gap_episode;
  if (gap_episode && swarm.has_gap_centre() && leader.known) {
    const Point gc = swarm.gap_centre();
    const float ax = leader.leader_position.x - gc.x;
    const float ay = leader.leader_position.y - gc.y;
    const float len = fm::hypot(ax, ay);
    const float along =
        len > 1.0e-3f ? ((fix.x_m - gc.x) * ax + (fix.y_m - gc.y) * ay) / len : -1.0f;
    emerged = len > 2.0f * cfg.exit_margin_m && along > cfg.exit_margin_m;
  }
  // Once out, out for the rest of the episode: an agent that avoidance or a neighbour moves
  // back over the exit line must not fall back to chasing its temporary leader.
  const bool turn_back = phase == can::Phase::TurnBack && swarm.assignment_applied();
  if (gap_episode && emerged && turn_back) emerged_ = true;
  emerged = emerged || (gap_episode && emerged_);
  // Stuck behind a wreck (StuckInQueue): out of the queue for the episode.
  if (stuck_.epoch != swarm.epoch() || phase == can::Phase::Formation) {
    stuck_ = StuckInQueue{};
    stuck_.anchor = {fix.x_m, fix.y_m};
    stuck_.epoch = swarm.epoch();
  }
  bool wider_search = false;
  if (queue && !emerged && !stuck_.out) {
    if (fm::hypot(fix.x_m - stuck_.anchor.x, fix.y_m - stuck_.anchor.y) >
        StuckInQueue::kProgressM) {
      stuck_.anchor = {fix.x_m, fix.y_m};
      stuck_.steps = 0;
    } else if (stuck_.steps < StuckInQueue::kAfterSteps) {
      ++stuck_.steps;
    }
    stuck_.out = members.left() > 0 && turn_back && stuck_.steps >= StuckInQueue::kAfterSteps;
  }
  if (dfrpsr && turn_back && emerged) {
    aim = fly_turn_back_slot(fix, others, swarm, cfg);
    mode = can::Mode::TurnBack;
  } else if (queue && stuck_.out) {  // the V slot if the leader went back to Reshape since
    aim = turn_back ? fly_turn_back_slot(fix, others, swarm, cfg)
                    : fly_v_slot(fix, others, swarm, cfg);
    mode = can::Mode::Reshape;
    wider_search = true;
  } else if (queue) {
    aim = fly_queue(fix, others, members, swarm, cfg);
    mode = aim.ok && fm::hypot(aim.target.x - fix.x_m, aim.target.y - fix.y_m) < cfg.queue_arrived_m
               ? can::Mode::Queue
               : can::Mode::Reshape;
  } else {
    aim = fly_v_slot(fix, others, swarm, cfg);
    if (dfrpsr && phase != can::Phase::Formation) mode = can::Mode::Reshape;
  }
  if (!aim.ok) {
    // No reference at all: before the first leader broadcast we are waiting (Standby); after
    // it, lost (Failsafe). Either way hover in place.
    out.mode = had_reference_ ? can::Mode::Failsafe : can::Mode::Standby;
    return out;
  }
  had_reference_ = true;
  out.ok = true;
  out.request = VelocityRequest{aim.velocity, aim.heading_rad, false, wider_search};
  out.target = aim.target;
  out.leader = aim.leader;
  out.mode = mode;
  return out;
}

// The V: the slot around the swarm leader's broadcast pose, with its velocity as
// feed-forward and a proportional pull onto the slot. Referencing every slot to the one
// leader keeps a long leg string-stable: errors do not travel down the leg through 100 ms
// broadcasts, as they do when each agent chases the one ahead. The agent reports as its leader
// the one ahead of it on the leg (the paper's immediate leader: d21, d31, d42, ...). Without
// the swarm leader's state it falls back to one spacing behind the agent ahead. With the
// chained reference (the paper's leader-follower V) that is the slot, whenever the agent
// ahead is heard.
FollowerPlanner::Aim FollowerPlanner::fly_v_slot(const hal::LocalizationFix& fix,
                                                 const NeighbourView& others,
                                                 const SwarmState& swarm,
                                                 const AgentConfig& cfg) const {
  const SlotTable& slots = swarm.slots();
  const std::uint8_t slot = slots.slot_of(cfg.id);
  const can::NodeId ahead = slots.agent_of(immediate_leader_slot(slot));
  NeighbourState ref;
  Offset offset = slot_offset(slot, cfg.v);
  if (chained_reference(slot, others, slots, cfg, ref)) {
    offset = offset_from_immediate_leader(slot, cfg.v);
  } else if (!others.state(swarm.leader(), ref)) {
    offset = offset_from_immediate_leader(slot, cfg.v);
    if (swarm.leads(ahead) || !others.state(ahead, ref)) return {};
  }
  return around(ref, offset, ahead, fix, cfg);
}

// The queue: queue spacing behind the temporary leader, along its direction of travel, so
// the queue traces the leader's path through the gap. The protocol is the paper's, on slot
// numbers (equal to IDs until a Turn-Back has reassigned the slots).
FollowerPlanner::Aim FollowerPlanner::fly_queue(const hal::LocalizationFix& fix,
                                                const NeighbourView& others,
                                                const Membership& members, const SwarmState& swarm,
                                                const AgentConfig& cfg) {
  // Slots as they were when the episode began: the queue keeps its order while the agents
  // that have come out already fly to their assigned slots.
  // An agent that is not a member (silent past its timeout) has left the queue: follow the one
  // ahead of it instead (the predecessor rule), back to the leader at most.
  const SlotTable& queue_slots = swarm.queue_slots();
  const std::uint8_t slot = queue_slots.slot_of(cfg.id);
  const std::uint8_t tl_slot =
      temporary_leader(slot, swarm.decision().merge, cfg.agent_count,
                       [&](std::uint8_t s) { return members.member(queue_slots.agent_of(s)); });
  const can::NodeId tl = queue_slots.agent_of(tl_slot);
  NeighbourState ref;
  if (tl == 0 || !others.state(tl, ref)) return fly_v_slot(fix, others, swarm, cfg);
  if (trail_.of != tl || trail_.epoch != swarm.epoch()) {
    trail_ = QueueTrail{};
    trail_.of = tl;
    trail_.epoch = swarm.epoch();
  }
  const float speed = fm::hypot(ref.velocity.x, ref.velocity.y);
  Point aim, tangent;
  if (trail_point(ref, cfg, aim, tangent)) {
    // On its path one spacing back, moving along the path at its speed.
    NeighbourState on_path = ref;
    on_path.velocity = {tangent.x * speed, tangent.y * speed};
    return track(aim, on_path, tl, fix, cfg);
  }
  // Not yet a spacing of path (the episode has just begun): behind it along its velocity.
  const Point dir = speed > 0.3f ? Point{ref.velocity.x / speed, ref.velocity.y / speed}
                                 : Point{fm::cos(ref.heading_rad), fm::sin(ref.heading_rad)};
  return track(
      {ref.position.x - dir.x * cfg.queue_spacing_m, ref.position.y - dir.y * cfg.queue_spacing_m},
      ref, tl, fix, cfg);
}

// Adds the temporary leader's position to its path when it has moved on by a sixteenth of
// the spacing, then walks the path back from it by one spacing: the point there and the
// path's direction at it. False while the path is shorter than that.
bool FollowerPlanner::trail_point(const NeighbourState& tl, const AgentConfig& cfg, Point& aim,
                                  Point& tangent) {
  constexpr std::size_t n = QueueTrail::kPoints;
  const float step = cfg.queue_spacing_m / 16.0f;
  const Point last = trail_.p[trail_.head];
  if (trail_.count == 0 || fm::hypot(tl.position.x - last.x, tl.position.y - last.y) >= step) {
    trail_.head = static_cast<std::uint8_t>(trail_.count == 0 ? 0u : (trail_.head + 1u) % n);
    trail_.p[trail_.head] = tl.position;
    if (trail_.count < n) ++trail_.count;
  }
  float left = cfg.queue_spacing_m;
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
FollowerPlanner::Aim FollowerPlanner::fly_turn_back_slot(const hal::LocalizationFix& fix,
                                                         const NeighbourView& others,
                                                         const SwarmState& swarm,
                                                         const AgentConfig& cfg) const {
  const SlotTable& slots = swarm.slots();
  const std::uint8_t slot = slots.slot_of(cfg.id);
  NeighbourState ref;
  if (chained_reference(slot, others, slots, cfg, ref)) {
    return around(ref, offset_from_immediate_leader(slot, cfg.v),
                  slots.agent_of(immediate_leader_slot(slot)), fix, cfg);
  }
  if (!others.state(swarm.leader(), ref)) return {};
  return around(ref, slot_offset(slot, cfg.v), swarm.leader(), fix, cfg);
}

}  // namespace swarm::fw
