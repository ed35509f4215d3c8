// The swarm leader: its route, the gap passage, and the swarm's phases (Algorithm 1 on the
// leader, where the Reshape&Avoidance decision is made and Turn-Back's registration runs).
#include "firmware/agent_controller.hpp"
#include "firmware/body_frame.hpp"
#include "firmware/fmath.hpp"
#include "firmware/formation.hpp"

namespace swarm::fw {
namespace {

float dot(Point a, Point b) {
  return a.x * b.x + a.y * b.y;
}

Point unit(Point v) {
  const float n = fm::hypot(v.x, v.y);
  return n > 1.0e-6f ? Point{v.x / n, v.y / n} : Point{1.0f, 0.0f};
}

// A gap of the scan in world coordinates: its centre and the axis through it (perpendicular to
// the line between its two nearest points, forward).
struct WorldGap {
  Point centre;
  Point axis;
};

WorldGap to_world(const Gap& g, Point here, float heading) {
  const BodyToWorld rotate(heading);
  const Point c = rotate(g.centre);
  const Point edge = rotate(g.left_point.x - g.right_point.x, g.left_point.y - g.right_point.y);
  return {{here.x + c.x, here.y + c.y}, unit({edge.y, -edge.x})};
}

// The same passage as `t`: its centre beside t's axis by less than half its width (at least
// same_gap_lateral_m), within same_gap_along_m along it (the far end of a passage comes into view
// from inside it and moves the nearest points along the passage), and its axis within 45 degrees of
// t's (not the space between two walls in a row, seen from the gap in the first).
bool same_passage(const GapTrack& t, const WorldGap& g, const AgentConfig& cfg) {
  const Point d{g.centre.x - t.centre.x, g.centre.y - t.centre.y};
  const float lateral = fm::abs(d.x * t.axis.y - d.y * t.axis.x);
  const float along = dot(d, t.axis);
  return lateral < fm::max(cfg.same_gap_lateral_m, 0.5f * t.width_m) &&
         along > -cfg.same_gap_along_m && along < cfg.same_gap_along_m &&
         dot(g.axis, t.axis) > 0.7071f;
}

}  // namespace

void AgentController::lead(hal::Tick now) {
  status_.role = can::Role::Leader;
  status_.leader = 0;
  const bool dfrpsr = cfg_.algorithm == Algorithm::Dfrpsr;
  const SwarmPose me{{fix_.x_m, fix_.y_m}, fix_.heading_rad, true};
  const bool turn_back = phase_ == can::Phase::TurnBack && assignment_applied_;
  if (dfrpsr) apply_gap_memory();
  nav_.step(detection_, fix_.heading_rad, me, current_shape(now), slots_, cfg_, dfrpsr, turn_back,
            &members_.registered());

  if (dfrpsr) {
    if (phase_ == can::Phase::Formation && nav_.psr()) {
      start_episode(nav_.decision());
    } else if (phase_ == can::Phase::TurnBack && detection_.obs_flag) {
      if (nav_.decision().reshape_case == can::ReshapeCase::Gap && gap_.latched &&
          queue_in_passage(now)) {
        // Obstacles again before the queue is out of the gap: the episode goes on (one
        // episode spanning both): back to Reshape, the same queue, the next gap latched when
        // in view, Turn-Back again after it. Another episode would reorder the queue (a fresh
        // merge, the slots of this Turn-Back) around agents still in the passage.
        phase_ = can::Phase::Reshape;
        registering_ = false;
        assignment_applied_ = false;
        assignment_frames_left_ = 0;
      } else {
        // Obstacles again while the V re-forms: another Reshape&Avoidance episode.
        nav_.finish();
        nav_.adopt(reshape_and_avoidance(detection_, fix_.heading_rad, cfg_.safe_dist_m));
        start_episode(nav_.decision());
      }
    }
    if (phase_ == can::Phase::Reshape && nav_.decision().reshape_case == can::ReshapeCase::Gap &&
        !track_gap()) {
      // A closer look found the latched gap narrower than Safe_dist: decide again without it
      // (another gap wide enough, else case 2, the obstacles as one), as another episode so
      // that every follower leaves the queue for the next decision.
      apply_gap_memory();
      nav_.finish();
      nav_.adopt(reshape_and_avoidance(detection_, fix_.heading_rad, cfg_.safe_dist_m));
      start_episode(nav_.decision());
    }
    if (phase_ == can::Phase::Reshape) {
      track_exit(now);
      // Turn-Back as soon as the leader is out: each follower turns back as it emerges.
      // (Only with the position of every member of the episode known: CShape must be
      // complete. A node silent past its timeout has left the episode and does not hold it.)
      if (exit_.known && !detection_.obs_flag &&
          complete(current_shape(now), cfg_.agent_count, &members_.members())) {
        start_registration(now);
      }
    }
    if (phase_ == can::Phase::TurnBack) {
      // start() (normalisation, the TPS kernel) had a step of its own: levels from the next.
      if (registering_ && registration_started_) {
        registration_started_ = false;
      } else if (registering_ && registration_.run(cfg_.registration_work_per_step)) {
        registering_ = false;
        assign_slots(&registration_.result());
      }
      if (assignment_applied_ && !nav_.psr()) {  // TShape == CShape: the formation is back
        phase_ = can::Phase::Formation;
        formation_announce_ = 10;  // said for a second, so every follower hears it
      }
    }
  }

  // On the route the V faces along the leg (its bearing, not the direction to the waypoint,
  // which swings with every fix error as the waypoint comes near); through a gap, along the
  // passage.
  float heading = fix_.heading_rad;
  const bool in_gap = phase_ == can::Phase::Reshape && gap_.latched && !gap_.passed;
  const Point v = in_gap ? gap_velocity() : route_velocity(heading);
  // Never through a gap narrower than Safe_dist, in any case: avoidance sees it closed.
  if (dfrpsr) close_narrow_gaps(scan_, detection_, cfg_.safe_dist_m);
  finish_velocity(now, v, heading, !in_gap);
  if (status_.avoiding) {
    status_.mode = dfrpsr ? can::Mode::Avoidance : can::Mode::SenseAvoid;
  } else if (phase_ == can::Phase::Reshape) {
    status_.mode = can::Mode::Reshape;
  } else if (phase_ == can::Phase::TurnBack) {
    status_.mode = can::Mode::TurnBack;
  } else {
    status_.mode = can::Mode::Formation;
  }
}

void AgentController::start_episode(const ReshapeDecision& d) {
  epoch_ = static_cast<std::uint8_t>(epoch_ + 1u);
  phase_ = can::Phase::Reshape;
  gap_ = GapTrack{};
  exit_ = ExitLine{};
  registering_ = false;
  assignment_applied_ = false;
  if (d.reshape_case == can::ReshapeCase::Gap) track_gap();
}

// Latches the gap of the current detection, follows it while it stays the same passage, and
// moves on to the next one once the leader is through (two gaps in a row). The latched width
// is the narrowest any look at the passage has shown (each look is an upper bound of the true
// width, docs/ALGORITHM.md "Gap width"). False when that has fallen below Safe_dist: the gap
// is then forgotten as a passage and remembered as too narrow.
bool AgentController::track_gap() {
  const Point here{fix_.x_m, fix_.y_m};
  if (gap_.latched && !gap_.passed) {
    // The passage as this scan sees it: the detected gap nearest the latched centre.
    const Gap* seen = nullptr;
    WorldGap seen_world{};
    float seen_d = 0.0f;
    for (std::uint8_t k = 0; k < detection_.gap_count; ++k) {
      const WorldGap w = to_world(detection_.gaps[k], here, fix_.heading_rad);
      if (!same_passage(gap_, w, cfg_)) continue;
      const float d = fm::hypot(w.centre.x - gap_.centre.x, w.centre.y - gap_.centre.y);
      if (seen == nullptr || d < seen_d) {
        seen = &detection_.gaps[k];
        seen_world = w;
        seen_d = d;
      }
    }
    if (seen != nullptr) {
      gap_.centre = seen_world.centre;
      gap_.axis = seen_world.axis;
      if (seen->exact) gap_.width_m = fm::min(gap_.width_m, seen->width_m);
      if (gap_.width_m < cfg_.safe_dist_m) {
        remember_narrow_gap(gap_);
        gap_ = GapTrack{};
        return false;
      }
    }
  }
  if (detection_.has_gap && detection_.gap.width_m >= cfg_.safe_dist_m) {
    const WorldGap w = to_world(detection_.gap, here, fix_.heading_rad);
    // Nothing latched yet, or through it and this is the next one, ahead.
    const bool take =
        !gap_.latched || (gap_.passed && !same_passage(gap_, w, cfg_) &&
                          dot({w.centre.x - here.x, w.centre.y - here.y}, w.axis) > 0.0f);
    if (take) {
      if (gap_.latched) exit_ = ExitLine{};
      gap_ = GapTrack{};
      gap_.latched = true;
      gap_.centre = w.centre;
      gap_.axis = w.axis;
      gap_.width_m = detection_.gap.width_m;
    }
  }
  if (gap_.latched && !gap_.passed) {
    const float along = dot({here.x - gap_.centre.x, here.y - gap_.centre.y}, gap_.axis);
    if (along > 1.0f && !walls_beside(scan_, 0.5f * gap_.width_m + 3.0f)) gap_.passed = true;
  }
  return true;
}

// Some follower is not yet out of the gap latched last (by the exit margin past its centre,
// as the followers judge it), or not known: the queue is still in the passage.
bool AgentController::queue_in_passage(hal::Tick now) const {
  for (can::NodeId id = 2; id <= cfg_.agent_count; ++id) {
    if (!members_.member(id)) continue;  // silent past its timeout: not waited for
    NeighbourState s;
    if (!neighbour(id, now, s)) return true;
    const Point d{s.position.x - gap_.centre.x, s.position.y - gap_.centre.y};
    if (dot(d, gap_.axis) < cfg_.exit_margin_m) return true;
  }
  return false;
}

void AgentController::remember_narrow_gap(const GapTrack& g) {
  GapTrack& slot = narrow_gaps_.gaps[narrow_gaps_.next];
  if (slot.latched) ++narrow_gaps_.overwritten;
  slot = g;
  slot.latched = true;
  narrow_gaps_.next =
      static_cast<std::uint8_t>((narrow_gaps_.next + 1u) % NarrowGapMemory::kCapacity);
}

// What the leader knows of the gaps in view: one it found too narrow stays too narrow (a look
// from farther or from another angle can only show it wider than it is). Then Detection::gap
// is chosen again.
void AgentController::apply_gap_memory() {
  const Point here{fix_.x_m, fix_.y_m};
  bool changed = false;
  for (std::uint8_t k = 0; k < detection_.gap_count; ++k) {
    Gap& g = detection_.gaps[k];
    const WorldGap w = to_world(g, here, fix_.heading_rad);
    for (const GapTrack& m : narrow_gaps_.gaps) {
      if (m.latched && same_passage(m, w, cfg_) && m.width_m < g.width_m) {
        g.width_m = m.width_m;
        changed = true;
      }
    }
  }
  if (changed) choose_gap(detection_, cfg_.safe_dist_m);
}

// The exit line: where the leader is once through the gap, or once no obstacle is ahead of
// it in the avoidance cases.
void AgentController::track_exit(hal::Tick) {
  if (exit_.known) return;
  const bool through = nav_.decision().reshape_case == can::ReshapeCase::Gap
                           ? gap_.latched && gap_.passed
                           : !detection_.obs_flag;
  if (!through) return;
  exit_.known = true;
  exit_.point = {fix_.x_m, fix_.y_m};
  exit_.axis =
      gap_.latched ? gap_.axis : Point{fm::cos(fix_.heading_rad), fm::sin(fix_.heading_rad)};
}

// Turn-Back: register the followers' current positions (CShape) onto the V slots 2..m+1
// around the leader's pose now (TShape), for the m followers that are members now (membership.hpp).
// The V shrinks from its tail: the survivors take the innermost slots, and the slots of the
// agents that are out (the outermost, m+2..n) stay empty; those agents keep them in the table
// (in ID order) so that it stays one permutation for every node. The registration then gets a
// fixed share of work units every step (registration_work_per_step).
void AgentController::start_registration(hal::Tick now) {
  phase_ = can::Phase::TurnBack;
  members_.freeze_registered();
  const std::uint8_t n = cfg_.agent_count;
  const Shape current = current_shape(now);
  std::array<float, 2 * kMaxAgents> src{};
  std::array<float, 2 * kMaxAgents> dst{};
  const BodyToWorld to_world(fix_.heading_rad);
  std::uint8_t m = 0;
  for (std::uint8_t id = 2; id <= n && id <= kMaxAgents; ++id) {
    if (!members_.member(id)) continue;
    registered_[m] = id;
    src[2u * m] = current.points(0, id - 1);
    src[2u * m + 1u] = current.points(1, id - 1);
    const Offset o = slot_offset(static_cast<std::uint8_t>(m + 2u), cfg_.v);
    const Point slot = to_world.at({fix_.x_m, fix_.y_m}, o);
    dst[2u * m] = slot.x;
    dst[2u * m + 1u] = slot.y;
    ++m;
  }
  if (n < 2) {
    assignment_applied_ = true;
    return;
  }
  if (m == 0) {  // every follower is out: nothing to register
    assign_slots(nullptr);
    return;
  }
  registration_.start(src.data(), dst.data(), m, turn_back_params());
  registering_ = true;
  registration_started_ = true;
}

// The table from the registration's permutation (r, over the registered followers; null when
// none was), the leader in slot 1 and the agents out of the episode in the slots after the
// registered ones, then sent to every agent.
void AgentController::assign_slots(const RegistrationResult* r) {
  const std::uint8_t n = cfg_.agent_count;
  assigned_.fill(0);
  assigned_[1] = 1;
  std::uint8_t next = 2;
  if (r != nullptr) {
    for (std::uint8_t i = 0; i < r->n; ++i) {
      assigned_[registered_[i]] = static_cast<std::uint8_t>(r->slot_of[i] + 2u);
    }
    next = static_cast<std::uint8_t>(next + r->n);
  }
  for (std::uint8_t id = 2; id <= n && id <= kMaxAgents; ++id) {
    if (assigned_[id] == 0) assigned_[id] = next++;
  }
  if (!slots_.assign(assigned_, n)) ++diag_.encode_errors;
  assignment_applied_ = true;
  assignment_frames_left_ = static_cast<std::uint8_t>(
      fm::min(255.0f, static_cast<float>(n) * static_cast<float>(cfg_.slot_repeats)));
  assignment_cursor_ = 0;
}

Point AgentController::route_velocity(float& heading) {
  if (!leg_origin_known_) {
    leg_origin_ = {fix_.x_m, fix_.y_m};
    leg_origin_known_ = true;
  }
  while (status_.waypoint < cfg_.route_length) {
    const Point w = cfg_.route[status_.waypoint];
    if (fm::hypot(w.x - fix_.x_m, w.y - fix_.y_m) > cfg_.waypoint_radius_m) break;
    leg_origin_ = w;
    ++status_.waypoint;
  }
  if (status_.waypoint >= cfg_.route_length) {
    status_.route_done = true;
    status_.target_valid = false;
    return {0.0f, 0.0f};  // destination reached: hover, facing as on the last leg
  }
  const Point w = cfg_.route[status_.waypoint];
  const Point leg{w.x - leg_origin_.x, w.y - leg_origin_.y};
  heading = fm::hypot(leg.x, leg.y) > cfg_.waypoint_radius_m
                ? fm::atan2(leg.y, leg.x)
                : fm::atan2(w.y - fix_.y_m, w.x - fix_.x_m);
  status_.target = w;
  status_.target_valid = true;
  const float dx = w.x - fix_.x_m;
  const float dy = w.y - fix_.y_m;
  const float d = fm::hypot(dx, dy);
  // Constant ground speed (the paper's assumption), slowing only into the final waypoint.
  float speed = cfg_.cruise_speed_mps;
  if (status_.waypoint + 1u == cfg_.route_length) speed = fm::min(speed, 0.5f * d);
  return {dx / d * speed, dy / d * speed};
}

// Pure pursuit of a point on the gap's axis a little ahead of the leader: aligned with the
// passage before it reaches it, at cruise speed (the swarm does not slow down).
Point AgentController::gap_velocity() {
  const Point here{fix_.x_m, fix_.y_m};
  const float along = dot({here.x - gap_.centre.x, here.y - gap_.centre.y}, gap_.axis);
  const float ahead = along + fm::max(cfg_.gap_lookahead_m, 3.0f * cfg_.cruise_speed_mps);
  const Point target{gap_.centre.x + gap_.axis.x * ahead, gap_.centre.y + gap_.axis.y * ahead};
  status_.target = target;
  status_.target_valid = true;
  const Point dir = unit({target.x - here.x, target.y - here.y});
  return {dir.x * cfg_.cruise_speed_mps, dir.y * cfg_.cruise_speed_mps};
}

}  // namespace swarm::fw
