#include "firmware/safety_filter.hpp"

#include <array>

#include "firmware/fmath.hpp"
#include "firmware/held_vehicles.hpp"
#include "firmware/safe_velocity.hpp"

namespace swarm::fw {
namespace {

Point limit(Point v, float max_speed) {
  const float speed = fm::hypot(v.x, v.y);
  if (speed <= max_speed || speed <= 0.0f) return v;
  const float k = max_speed / speed;
  return {v.x * k, v.y * k};
}

// Braking first. The vehicle moves its velocity towards the setpoint at its acceleration
// limit, along the difference: a command that also turns the velocity a lot leaves little of
// that acceleration for the braking the neighbours' constraints were planned with (half the
// vehicle's). When the velocity flown now breaks a neighbour's constraint, the command's change
// across that neighbour's direction is capped so that the braking towards it gets at least
// `brake`: a tangential part at most sqrt((accel / brake)^2 - 1) times the braking part.
// Agent 6 of the fault campaign's scene 791 was commanded 0.6 to 0.9 m/s slower towards agent
// 4 for 1.4 s and its velocity towards it fell by 0.05 m/s: the change commanded was sideways.
Point brake_first(Point own, Point command, const VelocityConstraints& safe, float accel,
                  float brake, float dt) {
  float worst = 0.0f;
  Point n{0.0f, 0.0f};
  for (std::size_t i = 0; i < safe.soft_count(); ++i) {
    const HalfPlane& h = safe.soft(i);
    const float over = own.x * h.normal.x + own.y * h.normal.y - h.bound;
    if (over > worst) {
      worst = over;
      n = h.normal;
    }
  }
  const Point d{command.x - own.x, command.y - own.y};
  if (!(worst > 0.0f) || !(brake > 0.0f) || fm::hypot(d.x, d.y) <= accel * dt) return command;
  const float along = d.x * n.x + d.y * n.y;  // < 0: braking towards the neighbour
  if (along >= 0.0f) return command;
  const Point across{d.x - along * n.x, d.y - along * n.y};
  const float across_len = fm::hypot(across.x, across.y);
  const float ratio = accel / brake;
  const float cap = fm::sqrt(fm::max(0.0f, ratio * ratio - 1.0f)) * -along;
  if (across_len <= cap) return command;
  const float k = cap / across_len;
  return {own.x + along * n.x + k * across.x, own.y + along * n.y + k * across.y};
}

}  // namespace

SafeCommand SafetyFilter::filter(const VelocityRequest& request, const hal::LocalizationFix& fix,
                                 hal::RangeScan& scan, const Detection& detection,
                                 const NeighbourView& neighbours, can::NodeId self,
                                 const AgentConfig& cfg) {
  // What the layers below reason about is a velocity the vehicle can fly: a slot far away
  // asks for tens of m/s (gain times error), and the avoidance corridor (3 s ahead at that
  // speed) would reach far beyond the sensor.
  Point v = limit(request.velocity, cfg.max_speed_mps);
  // Never through a gap narrower than Safe_dist, in any case: avoidance sees it closed.
  if (cfg.algorithm == Algorithm::Dfrpsr) close_narrow_gaps(scan, detection, cfg.safe_dist_m);
  // Plain floats, so that the 64 entries are not cleared every step (only n_near are read).
  struct Vec {
    float x, y;
  };
  struct Near {
    Vec offset;
    Vec velocity;
    float distance;
    float age_s;
    bool reciprocal;  // it runs this layer too (not hovering in standby or failsafe)
    bool yields;      // heard and flying (not held, standby or failsafe): it makes way
  };
  std::array<Near, kMaxAgents> near;
  std::size_t n_near = 0;
  for (std::uint8_t id = 1; id <= cfg.agent_count && id <= kMaxAgents; ++id) {
    if (id == self) continue;
    NeighbourState s;
    Point last;
    if (neighbours.locate(id, s)) {
      const Point off{s.position.x - fix.x_m, s.position.y - fix.y_m};
      const float d = fm::hypot(off.x, off.y);
      if (d >= cfg.neighbour_reach_m || d <= 1.0e-3f) continue;
      neighbours.describe(id, s);  // the rest of its state only for the few within reach
      const bool reciprocal =
          !whole_correction_ && s.mode != can::Mode::Standby && s.mode != can::Mode::Failsafe;
      const bool flying = s.mode != can::Mode::Standby && s.mode != can::Mode::Failsafe;
      near[n_near++] = {{off.x, off.y}, {s.velocity.x, s.velocity.y}, d, s.age_s, reciprocal,
                        flying};
    } else if (neighbours.held(id, Point{fix.x_m, fix.y_m}, cfg.link_loss_hold_s,
                               cfg.max_accel_mps2, last)) {
      // An agent gone silent is held where it may have come to a stop, for good, at rest and
      // not reacting (what a vehicle's link-loss failsafe does: fly the last setpoint for its
      // hold time, brake and hover): on the segment from its last pose along its last
      // velocity (held_vehicles.hpp), the point of it nearest to us. A crashed agent is an
      // obstacle no frame of it would ever place; held at its last pose alone, the survivors
      // met it 1 to 4 m further on (the fault campaign's separation violations). One whose
      // transmitter alone failed flies on and hears us: it keeps clear of us itself, whole
      // (SwarmState::unheard). Forgetting it after 24 s let the survivors fly into the
      // crashed leader hovering at the gap's mouth (0.06 m, fault_leader_crash): safety
      // first (docs/ALGORITHM.md "Leader loss").
      const Point off{last.x - fix.x_m, last.y - fix.y_m};
      const float d = fm::hypot(off.x, off.y);
      if (d >= cfg.neighbour_reach_m || d <= 1.0e-3f) continue;
      near[n_near++] = {{off.x, off.y}, {0.0f, 0.0f}, d, 0.0f, false, false};
    }
  }
  // Neighbours close by are obstacles to avoidance's corridor, so a dodge never aims at one.
  // Those that make way (heard, flying: not held, standby or failsafe) first.
  std::array<Point, kMaxAgents> close{};
  std::size_t n_close = 0, n_yielding = 0;
  for (int pass = 0; pass < 2; ++pass) {
    for (std::size_t i = 0; i < n_near; ++i) {
      if (near[i].distance < 2.0f * cfg.separation_m && near[i].yields == (pass == 0)) {
        close[n_close++] = {near[i].offset.x, near[i].offset.y};
      }
    }
    if (pass == 0) n_yielding = n_close;
  }
  AvoidParams ap;
  ap.corridor_half_width_m = cfg.avoid_half_width_m;
  ap.may_turn_back = request.may_turn_back;
  ap.keep_side_past_agents = request.may_turn_back;  // the DFRPSR leader: its side is the swarm's
  const AvoidResult a = avoid_obstacles(scan, fix.heading_rad, v, ap, avoid_state_, close.data(),
                                        n_close, Point{fix.x_m, fix.y_m}, n_yielding);
  SafeCommand out;
  out.avoiding = a.active;

  // The safety layer. Braking is planned with half the vehicle's acceleration (the rest is
  // for the manoeuvre and what the plan does not know); the command takes effect from the
  // next tick. Obstacles (hard): every return of our own scan, a corridor half-width short.
  const float dt = neighbours.dt_s;
  const float brake = 0.5f * cfg.max_accel_mps2;
  VelocityConstraints safe;
  // Open air (most steps): the detection swept this scan (unchanged since: close_narrow_gaps
  // edits only gaps) with the limit add_obstacle_constraints() takes and found no return, so
  // that would add nothing; its own sweep of every beam is not repeated.
  if (!detection.open_air) {
    add_obstacle_constraints(scan, fix.heading_rad, cfg.avoid_half_width_m, brake, dt,
                             cfg.max_speed_mps, safe);
  }
  // Neighbours (soft): towards each, the pair may close no faster than it could still stop
  // before the separation distance plus a margin (position errors). Its state is age_s old:
  // since then it may have moved up to a t^2 / 2 off its extrapolation and changed its
  // velocity by up to a t, both taken off what is allowed. Inside the separation distance the
  // pair must open up. A neighbour that runs this layer too takes half of the correction
  // (reciprocal, as in ORCA): our velocity towards it may exceed the mean of the two current
  // velocities by half the allowed closing, but never the neighbour's velocity by more than
  // the allowed closing (below). (Taking it all always, each agent must also flee a neighbour
  // closing in from behind: in a file of agents the constraints then contradict each other.)
  // A hovering one (standby, failsafe) does nothing: we take all of it.
  const float margin = 1.0f;
  const Point own{fix.vx_mps, fix.vy_mps};
  for (std::size_t i = 0; i < n_near; ++i) {
    const Near& nb = near[i];
    const Point n{nb.offset.x / nb.distance, nb.offset.y / nb.distance};
    const float t = nb.age_s;
    const float room = nb.distance - cfg.separation_m - margin - 0.5f * cfg.max_accel_mps2 * t * t;
    // Inside the margin a pair that both run the layer may hold (neither closes); one that
    // does not react, or is only held where it may have stopped (a crashed vehicle's
    // segment, good to about a metre), is pushed back out to the margin: held at 3.2 m by
    // the estimate, crashed agent 2 was 2.61 m from agent 6 (fault campaign scene 569).
    const float inside = nb.reciprocal ? fm::max(0.0f, cfg.separation_m - nb.distance) : -room;
    float allowed =
        room > 0.0f ? closing_speed_limit(room, brake, dt) : -cfg.separation_gain_per_s * inside;
    allowed -= cfg.max_accel_mps2 * t;
    const float theirs = nb.velocity.x * n.x + nb.velocity.y * n.y;
    // Shared is only the room left: a pair that already closes faster than allowed is not
    // being corrected by the other half (the other pinned by a wall, hovering in avoidance,
    // or slower to brake than we assumed), and halving the excess let us close on it to
    // 2.27 m (the fault campaign's scenes 30, 87, 132). Then we take the whole excess.
    const float whole = theirs + allowed;
    float bound = nb.reciprocal
                      ? fm::min(0.5f * (own.x * n.x + own.y * n.y + theirs + allowed), whole)
                      : whole;
    // Behind one that moves away, the room its motion makes is only its braking distance:
    // it may stop (pinned by a wall, braking for its own neighbour) at up to the vehicle's
    // acceleration, while we plan to brake at half of it. Our own velocity towards it stays
    // what can still stop short of where it would stop (the following-distance rule of
    // Responsibility-Sensitive Safety, Shalev-Shwartz et al. 2017): crediting its velocity
    // whole, followers ran into a leader that came to a stop at a wall, to 2.01 m (the fault
    // campaign's 8 runs of that kind, docs/ALGORITHM.md "Separation under frame loss").
    const float receding = fm::max(0.0f, theirs - cfg.max_accel_mps2 * t);
    if (receding > 0.0f) {
      const float stop_room = room + 0.5f * receding * receding / cfg.max_accel_mps2;
      bound = fm::min(bound, closing_speed_limit(stop_room, brake, dt));
    }
    if (bound < cfg.max_speed_mps) safe.add_soft(n, bound);  // else no velocity breaks it
  }
  const VelocityConstraints::Result r = safe.solve(a.velocity, cfg.max_speed_mps);
  out.infeasible = !r.feasible;
  v = brake_first(own, r.velocity, safe, cfg.max_accel_mps2, brake, dt);
  const float speed = fm::hypot(v.x, v.y);
  const bool along = speed > 0.2f && !(request.hold_heading && !out.avoiding);
  out.setpoint = {v.x, v.y, along ? fm::atan2(v.y, v.x) : request.heading_if_slow};
  return out;
}

}  // namespace swarm::fw
