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

}  // namespace

void AgentController::lead(hal::Tick now) {
  status_.role = can::Role::Leader;
  status_.leader = 0;
  const bool dfrpsr = cfg_.algorithm == Algorithm::Dfrpsr;
  const SwarmPose me{{fix_.x_m, fix_.y_m}, fix_.heading_rad, true};
  const bool turn_back = phase_ == can::Phase::TurnBack && assignment_applied_;
  nav_.step(detection_, fix_.heading_rad, me, current_shape(now), slots_, cfg_, dfrpsr, turn_back);

  if (dfrpsr) {
    if (phase_ == can::Phase::Formation && nav_.psr()) {
      start_episode(nav_.decision());
    } else if (phase_ == can::Phase::TurnBack && detection_.obs_flag) {
      // Obstacles again while the V re-forms: another Reshape&Avoidance episode.
      nav_.finish();
      nav_.adopt(reshape_and_avoidance(detection_, fix_.heading_rad, cfg_.safe_dist_m));
      start_episode(nav_.decision());
    }
    if (phase_ == can::Phase::Reshape) {
      if (nav_.decision().reshape_case == can::ReshapeCase::Gap) track_gap();
      track_exit(now);
      // Turn-Back as soon as the leader is out: each follower turns back as it emerges.
      // (Only with every follower's position known: CShape must be complete.)
      if (exit_.known && !detection_.obs_flag && complete(current_shape(now), cfg_.agent_count)) {
        start_registration(now);
      }
    }
    if (phase_ == can::Phase::TurnBack) {
      // start() (normalisation, the TPS kernel) had a step of its own: levels from the next.
      if (registering_ && registration_started_) {
        registration_started_ = false;
      } else if (registering_ && registration_.run(cfg_.registration_work_per_step)) {
        registering_ = false;
        const RegistrationResult& r = registration_.result();
        assigned_.fill(0);
        assigned_[1] = 1;
        for (std::uint8_t i = 0; i < r.n; ++i) {
          assigned_[i + 2u] = static_cast<std::uint8_t>(r.slot_of[i] + 2u);
        }
        if (!slots_.assign(assigned_, cfg_.agent_count)) ++diag_.encode_errors;
        assignment_applied_ = true;
        assignment_frames_left_ = static_cast<std::uint8_t>(fm::min(
            255.0f, static_cast<float>(cfg_.agent_count) * static_cast<float>(cfg_.slot_repeats)));
        assignment_cursor_ = 0;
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
// moves on to the next one once the leader is through (two gaps in a row).
void AgentController::track_gap() {
  const Point here{fix_.x_m, fix_.y_m};
  if (detection_.has_gap && detection_.gap.width_m >= cfg_.safe_dist_m) {
    const Gap& g = detection_.gap;
    const Point c = BodyToWorld(fix_.heading_rad)(g.centre);
    const Point centre{here.x + c.x, here.y + c.y};
    const Point edge = BodyToWorld(fix_.heading_rad)(g.left_point.x - g.right_point.x,
                                                     g.left_point.y - g.right_point.y);
    const Point axis = unit({edge.y, -edge.x});  // perpendicular to the edges, forward
    bool take = !gap_.latched;
    if (gap_.latched) {
      const Point d{centre.x - gap_.centre.x, centre.y - gap_.centre.y};
      const float lateral = fm::abs(d.x * gap_.axis.y - d.y * gap_.axis.x);
      const float along = dot(d, gap_.axis);
      const bool same = lateral < fm::max(cfg_.same_gap_lateral_m, 0.5f * gap_.width_m) &&
                        along > -cfg_.same_gap_along_m && along < cfg_.same_gap_along_m;
      // The same passage (its far end comes into view from inside it), or the next one.
      take = same ? !gap_.passed
                  : (gap_.passed && dot({centre.x - here.x, centre.y - here.y}, axis) > 0.0f);
      if (!same && take) exit_ = ExitLine{};
    }
    if (take) {
      gap_.latched = true;
      gap_.passed = false;
      gap_.centre = centre;
      gap_.axis = axis;
      gap_.width_m = g.width_m;
    }
  }
  if (gap_.latched && !gap_.passed) {
    const float along = dot({here.x - gap_.centre.x, here.y - gap_.centre.y}, gap_.axis);
    if (along > 1.0f && !walls_beside(scan_, 0.5f * gap_.width_m + 3.0f)) gap_.passed = true;
  }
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

// Turn-Back: register the followers' current positions (CShape) onto the V slots 2..n
// around the leader's pose now (TShape). The registration then gets a fixed share of work
// units every step (registration_work_per_step).
void AgentController::start_registration(hal::Tick now) {
  phase_ = can::Phase::TurnBack;
  const std::uint8_t n = cfg_.agent_count;
  if (n < 2) {
    assignment_applied_ = true;
    return;
  }
  const Shape current = current_shape(now);
  std::array<float, 2 * kMaxAgents> src{};
  std::array<float, 2 * kMaxAgents> dst{};
  const BodyToWorld to_world(fix_.heading_rad);
  for (std::uint8_t i = 0; i + 1u < n; ++i) {
    const auto id = static_cast<std::uint8_t>(i + 2u);
    src[2u * i] = current.points(0, id - 1);
    src[2u * i + 1u] = current.points(1, id - 1);
    const Offset o = slot_offset(id, cfg_.v);  // slot i + 2
    const Point slot = to_world.at({fix_.x_m, fix_.y_m}, o);
    dst[2u * i] = slot.x;
    dst[2u * i + 1u] = slot.y;
  }
  registration_.start(src.data(), dst.data(), static_cast<std::uint8_t>(n - 1u),
                      turn_back_params());
  registering_ = true;
  registration_started_ = true;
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
