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
  struct Near {
    Point offset;
    Point velocity;
    float distance;
    float age_s;
    bool reciprocal;  // it runs this layer too (not hovering in standby or failsafe)
  };
  std::array<Near, kMaxAgents> near{};
  std::size_t n_near = 0;
  for (std::uint8_t id = 1; id <= cfg.agent_count && id <= kMaxAgents; ++id) {
    if (id == self) continue;
    NeighbourState s;
    Point last;
    if (neighbours.state(id, s)) {
      const Point off{s.position.x - fix.x_m, s.position.y - fix.y_m};
      const float d = fm::hypot(off.x, off.y);
      if (d >= cfg.neighbour_reach_m || d <= 1.0e-3f) continue;
      const bool reciprocal =
          !whole_correction_ && s.mode != can::Mode::Standby && s.mode != can::Mode::Failsafe;
      near[n_near++] = {off, s.velocity, d, s.age_s, reciprocal};
    } else if (neighbours.held(id, Point{fix.x_m, fix.y_m}, kLinkLossHoldS, cfg.max_accel_mps2,
                               last)) {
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
      near[n_near++] = {off, Point{0.0f, 0.0f}, d, 0.0f, false};
    }
  }
  // Neighbours close by are obstacles to avoidance's corridor, so a dodge never aims at one.
  std::array<Point, kMaxAgents> close{};
  std::size_t n_close = 0;
  for (std::size_t i = 0; i < n_near; ++i) {
    if (near[i].distance < 2.0f * cfg.separation_m) close[n_close++] = near[i].offset;
  }
  AvoidParams ap;
  ap.corridor_half_width_m = cfg.avoid_half_width_m;
  ap.may_turn_back = request.may_turn_back;
  const AvoidResult a = avoid_obstacles(scan, fix.heading_rad, v, ap, avoid_state_, close.data(),
                                        n_close, Point{fix.x_m, fix.y_m});
  SafeCommand out;
  out.avoiding = a.active;

  // The safety layer. Braking is planned with half the vehicle's acceleration (the rest is
  // for the manoeuvre and what the plan does not know); the command takes effect from the
  // next tick. Obstacles (hard): every return of our own scan, a corridor half-width short.
  const float dt = neighbours.dt_s;
  const float brake = 0.5f * cfg.max_accel_mps2;
  VelocityConstraints safe;
  add_obstacle_constraints(scan, fix.heading_rad, cfg.avoid_half_width_m, brake, dt,
                           cfg.max_speed_mps, safe);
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
    float allowed =
        room > 0.0f ? closing_speed_limit(room, brake, dt)
                    : -cfg.separation_gain_per_s * fm::max(0.0f, cfg.separation_m - nb.distance);
    allowed -= cfg.max_accel_mps2 * t;
    const float theirs = nb.velocity.x * n.x + nb.velocity.y * n.y;
    // Shared is only the room left: a pair that already closes faster than allowed is not
    // being corrected by the other half (the other pinned by a wall, hovering in avoidance,
    // or slower to brake than we assumed), and halving the excess let us close on it to
    // 2.27 m (the fault campaign's scenes 30, 87, 132). Then we take the whole excess.
    const float whole = theirs + allowed;
    const float bound = nb.reciprocal
                            ? fm::min(0.5f * (own.x * n.x + own.y * n.y + theirs + allowed), whole)
                            : whole;
    if (bound < cfg.max_speed_mps) safe.add_soft(n, bound);  // else no velocity breaks it
  }
  const VelocityConstraints::Result r = safe.solve(a.velocity, cfg.max_speed_mps);
  out.infeasible = !r.feasible;
  v = r.velocity;
  const float speed = fm::hypot(v.x, v.y);
  const bool along = speed > 0.2f && !(request.hold_heading && !out.avoiding);
  out.setpoint = {v.x, v.y, along ? fm::atan2(v.y, v.x) : request.heading_if_slow};
  return out;
}

}  // namespace swarm::fw
