// The swarm leader's planner: its route, the gap passage, and the swarm's phases (Algorithm 1
// on the leader, where the Reshape&Avoidance decision is made and Turn-Back's registration
// runs).
#include "firmware/leader_planner.hpp"

#include "firmware/body_frame.hpp"
#include "firmware/fmath.hpp"
#include "firmware/formation.hpp"

namespace swarm::fw {

LeaderPlan LeaderPlanner::plan(const hal::LocalizationFix& fix, const hal::RangeScan& scan,
                               Detection& detection, const NeighbourView& others,
                               const Membership& members, SwarmState& swarm,
                               const AgentConfig& cfg) {
  LeaderPlan out;
  const bool dfrpsr = cfg.algorithm == Algorithm::Dfrpsr;
  const SwarmPose me{{fix.x_m, fix.y_m}, fix.heading_rad, true};
  const bool turn_back = swarm.phase() == can::Phase::TurnBack && swarm.assignment_applied();
  if (dfrpsr) passage_.apply_memory(detection, fix, cfg, scan.max_range_m);
  swarm.navigate(detection, fix.heading_rad, me,
                 current_shape(fix, others, cfg.id, cfg.agent_count), cfg, dfrpsr, turn_back,
                 &members.registered());

  if (dfrpsr) {
    if (swarm.phase() == can::Phase::Formation && swarm.navigation().psr()) {
      re_form_ = false;  // the episode's Turn-Back re-forms the V
      start_episode(fix, scan, detection, swarm, cfg);
    } else if (re_form_ && swarm.phase() == can::Phase::Formation && !detection.obs_flag &&
               complete(current_shape(fix, others, cfg.id, cfg.agent_count), cfg.agent_count,
                        &members.members())) {
      re_form_ = false;  // a take-over: the V around the successor, over the members
      start_registration(fix, others, members, swarm, cfg, out);
    } else if (swarm.phase() == can::Phase::TurnBack && detection.obs_flag) {
      if (swarm.decision().reshape_case == can::ReshapeCase::Gap && passage_.gap().latched &&
          passage_.queue_in_passage(others, members, swarm.leader(), cfg)) {
        // Obstacles again before the queue is out of the gap: the episode goes on (one
        // episode spanning both): back to Reshape, the same queue, the next gap latched when
        // in view, Turn-Back again after it. Another episode would reorder the queue (a fresh
        // merge, the slots of this Turn-Back) around agents still in the passage.
        swarm.continue_episode();
        registering_ = false;
        out.announce.slots = Announcements::Slots::Stop;
      } else {
        // Obstacles again while the V re-forms: another Reshape&Avoidance episode.
        swarm.redecide(reshape_and_avoidance(detection, fix.heading_rad, cfg.safe_dist_m));
        start_episode(fix, scan, detection, swarm, cfg);
      }
    }
    if (swarm.phase() == can::Phase::Reshape &&
        swarm.decision().reshape_case == can::ReshapeCase::Gap &&
        !passage_.track(detection, fix, scan, cfg)) {
      // A closer look found the latched gap narrower than Safe_dist: decide again without it
      // (another gap wide enough, else case 2, the obstacles as one), as another episode so
      // that every follower leaves the queue for the next decision.
      passage_.apply_memory(detection, fix, cfg, scan.max_range_m);
      swarm.redecide(reshape_and_avoidance(detection, fix.heading_rad, cfg.safe_dist_m));
      start_episode(fix, scan, detection, swarm, cfg);
    }
    if (swarm.phase() == can::Phase::Reshape) {
      passage_.mark_committed(detection, fix, cfg);
      passage_.track_exit(swarm.decision(), detection, fix);
      // Turn-Back as soon as the leader is out: each follower turns back as it emerges.
      // (Only with the position of every member of the episode known: CShape must be
      // complete. A node silent past its timeout has left the episode and does not hold it.)
      if (passage_.exit_line().known && !detection.obs_flag &&
          complete(current_shape(fix, others, cfg.id, cfg.agent_count), cfg.agent_count,
                   &members.members())) {
        start_registration(fix, others, members, swarm, cfg, out);
      }
    }
    if (swarm.phase() == can::Phase::TurnBack) {
      // start() (normalisation, the TPS kernel) had a step of its own: levels from the next.
      if (registering_ && registration_started_) {
        registration_started_ = false;
      } else if (registering_ && registration_.run(cfg.registration_work_per_step)) {
        registering_ = false;
        assign_slots(&registration_.result(), swarm, cfg, out);
      }
      if (swarm.assignment_applied() && !swarm.navigation().psr()) {
        swarm.formation_regained();  // TShape == CShape: the formation is back
        out.announce.formation_regained = true;
      }
    }
  }

  // On the route the V faces along the leg (its bearing, not the direction to the waypoint,
  // which swings with every fix error as the waypoint comes near); through a gap, along the
  // passage.
  float heading = fix.heading_rad;
  const bool in_gap =
      swarm.phase() == can::Phase::Reshape && passage_.gap().latched && !passage_.gap().passed;
  Point v;
  if (in_gap) {
    v = passage_.velocity(fix, cfg, out.target);
    out.target_valid = true;
  } else {
    v = route_.velocity(fix, cfg, heading, out.target, out.target_valid);
  }
  // A dead end (the way on closed, a crashed vehicle's disc in a passage) is left the way the
  // leader came, and gone round (avoidance.hpp): the leader hovering in it holds the mission.
  out.request = VelocityRequest{v, heading, !in_gap, dfrpsr};
  if (swarm.phase() == can::Phase::Reshape) {
    out.mode = can::Mode::Reshape;
  } else if (swarm.phase() == can::Phase::TurnBack) {
    out.mode = can::Mode::TurnBack;
  } else {
    out.mode = can::Mode::Formation;
  }
  return out;
}

void LeaderPlanner::take_over(const hal::LocalizationFix& fix, SwarmState& swarm,
                              const AgentConfig& cfg) {
  swarm.take_over();
  passage_.restart();
  registering_ = false;
  registration_started_ = false;
  re_form_ = cfg.algorithm == Algorithm::Dfrpsr;
  if (fix.valid) route_.resume(fix, cfg);
}

void LeaderPlanner::start_episode(const hal::LocalizationFix& fix, const hal::RangeScan& scan,
                                  const Detection& detection, SwarmState& swarm,
                                  const AgentConfig& cfg) {
  swarm.begin_episode();
  passage_.restart();
  registering_ = false;
  if (swarm.decision().reshape_case == can::ReshapeCase::Gap) {
    passage_.track(detection, fix, scan, cfg);
  }
}

// Turn-Back: register the followers' current positions (CShape) onto the V slots 2..m+1
// around the leader's pose now (TShape), for the m followers that are members now
// (membership.hpp). The V shrinks from its tail: the survivors take the innermost slots, and
// the slots of the agents that are out (the outermost, m+2..n) stay empty; those agents keep
// them in the table (in ID order) so that it stays one permutation for every node. The
// registration then gets a fixed share of work units every step (registration_work_per_step).
void LeaderPlanner::start_registration(const hal::LocalizationFix& fix, const NeighbourView& others,
                                       const Membership& members, SwarmState& swarm,
                                       const AgentConfig& cfg, LeaderPlan& out) {
  swarm.begin_turn_back();
  out.freeze_registered = true;
  const std::uint8_t n = cfg.agent_count;
  const Shape current = current_shape(fix, others, cfg.id, n);
  std::array<float, 2 * kMaxAgents> src{};
  std::array<float, 2 * kMaxAgents> dst{};
  const BodyToWorld to_world(fix.heading_rad);
  std::uint8_t m = 0;
  for (std::uint8_t id = 1; id <= n && id <= kMaxAgents; ++id) {
    if (swarm.leads(id) || !members.member(id)) continue;
    registered_[m] = id;
    src[2u * m] = current.points(0, id - 1);
    src[2u * m + 1u] = current.points(1, id - 1);
    const Offset o = slot_offset(static_cast<std::uint8_t>(m + 2u), cfg.v);
    const Point slot = to_world.at({fix.x_m, fix.y_m}, o);
    dst[2u * m] = slot.x;
    dst[2u * m + 1u] = slot.y;
    ++m;
  }
  if (n < 2) {
    swarm.assignment_in_force();
    return;
  }
  if (m == 0) {  // every follower is out: nothing to register
    assign_slots(nullptr, swarm, cfg, out);
    return;
  }
  registration_.start(src.data(), dst.data(), m, turn_back_params());
  registering_ = true;
  registration_started_ = true;
}

// The table from the registration's permutation (r, over the registered followers; null when
// none was), the leader in slot 1 and the agents out of the episode in the slots after the
// registered ones, then sent to every agent.
void LeaderPlanner::assign_slots(const RegistrationResult* r, SwarmState& swarm,
                                 const AgentConfig& cfg, LeaderPlan& out) {
  const std::uint8_t n = cfg.agent_count;
  std::array<std::uint8_t, kMaxAgents + 1> assigned{};
  if (swarm.leader() <= kMaxAgents) assigned[swarm.leader()] = 1;
  std::uint8_t next = 2;
  if (r != nullptr) {
    for (std::uint8_t i = 0; i < r->n; ++i) {
      assigned[registered_[i]] = static_cast<std::uint8_t>(r->slot_of[i] + 2u);
    }
    next = static_cast<std::uint8_t>(next + r->n);
  }
  for (std::uint8_t id = 1; id <= n && id <= kMaxAgents; ++id) {
    if (assigned[id] == 0) assigned[id] = next++;
  }
  if (!swarm.apply_assignment(assigned, n)) ++out.tables_rejected;
  out.announce.slots = Announcements::Slots::Start;
}

void Route::resume(const hal::LocalizationFix& fix, const AgentConfig& cfg) {
  if (cfg.route_length == 0) return;
  const Point p{fix.x_m, fix.y_m};
  const Point w0 = cfg.route[0];
  std::uint8_t best = 0;
  float best_d = fm::hypot(w0.x - p.x, w0.y - p.y);
  for (std::uint8_t i = 1; i < cfg.route_length; ++i) {
    const Point a = cfg.route[i - 1u];
    const Point b = cfg.route[i];
    const Point ab{b.x - a.x, b.y - a.y};
    const float len2 = ab.x * ab.x + ab.y * ab.y;
    float t = len2 > 0.0f ? ((p.x - a.x) * ab.x + (p.y - a.y) * ab.y) / len2 : 0.0f;
    t = fm::min(fm::max(t, 0.0f), 1.0f);
    const float d = fm::hypot(a.x + t * ab.x - p.x, a.y + t * ab.y - p.y);
    if (d < best_d) {
      best_d = d;
      best = i;
    }
  }
  waypoint_ = best;
  leg_origin_ = best == 0 ? p : cfg.route[best - 1u];
  leg_origin_known_ = true;
  done_ = false;
}

Point Route::velocity(const hal::LocalizationFix& fix, const AgentConfig& cfg, float& heading,
                      Point& target, bool& target_valid) {
  if (!leg_origin_known_) {
    leg_origin_ = {fix.x_m, fix.y_m};
    leg_origin_known_ = true;
  }
  while (waypoint_ < cfg.route_length) {
    const Point w = cfg.route[waypoint_];
    if (fm::hypot(w.x - fix.x_m, w.y - fix.y_m) > cfg.waypoint_radius_m) break;
    leg_origin_ = w;
    ++waypoint_;
  }
  if (waypoint_ >= cfg.route_length) {
    done_ = true;
    target_valid = false;
    return {0.0f, 0.0f};  // destination reached: hover, facing as on the last leg
  }
  const Point w = cfg.route[waypoint_];
  const Point leg{w.x - leg_origin_.x, w.y - leg_origin_.y};
  heading = fm::hypot(leg.x, leg.y) > cfg.waypoint_radius_m
                ? fm::atan2(leg.y, leg.x)
                : fm::atan2(w.y - fix.y_m, w.x - fix.x_m);
  target = w;
  target_valid = true;
  const float dx = w.x - fix.x_m;
  const float dy = w.y - fix.y_m;
  const float d = fm::hypot(dx, dy);
  // Constant ground speed (the paper's assumption), slowing only into the final waypoint.
  float speed = cfg.cruise_speed_mps;
  if (waypoint_ + 1u == cfg.route_length) speed = fm::min(speed, 0.5f * d);
  return {dx / d * speed, dy / d * speed};
}

}  // namespace swarm::fw
