#include "firmware/agent_controller.hpp"

#include "firmware/fmath.hpp"
#include "firmware/formation.hpp"

namespace swarm::fw {
namespace {

constexpr float kDegPerRad = fm::kDegPerRad;

Point rotate(Offset o, float heading) {
  const float c = fm::cos(heading);
  const float s = fm::sin(heading);
  return {c * o.forward_m - s * o.left_m, s * o.forward_m + c * o.left_m};
}

// Limits a velocity to a speed, keeping its direction.
Point limit(Point v, float max_speed) {
  const float speed = fm::hypot(v.x, v.y);
  if (speed <= max_speed || speed <= 0.0f) return v;
  const float k = max_speed / speed;
  return {v.x * k, v.y * k};
}

std::uint8_t saturate8(std::uint32_t v) {
  return v > 255u ? std::uint8_t{255} : static_cast<std::uint8_t>(v);
}

}  // namespace

AgentController::AgentController(const AgentConfig& config, hal::Hal hal)
    : cfg_(config), hal_(hal) {
  status_.slot = cfg_.id;
  status_.role = cfg_.id == 1 ? can::Role::Leader : can::Role::Follower;
}

float AgentController::dt_s() const {
  return static_cast<float>(hal_.clock.tick_period_us()) * 1.0e-6f;
}

void AgentController::step() {
  const hal::Tick now = hal_.clock.now();
  switch (clock_.advance(now)) {
    case StepClock::Verdict::Repeated:
      ++diag_.repeated_ticks;
      return;
    case StepClock::Verdict::First:
      boot_tick_ = now;
      break;
    case StepClock::Verdict::OnTime:
    case StepClock::Verdict::Overrun:
      break;
  }
  diag_.overruns = clock_.overruns();
  ++diag_.steps;

  receive(now);
  fix_ = hal_.localization.read();
  hal_.range.read(scan_);
  control(now);
  broadcast(now);
}

// --- receiving -----------------------------------------------------------------------------

void AgentController::receive(hal::Tick now) {
  can::Frame f;
  std::size_t n = 0;
  while (n < kMaxRxFramesPerStep && hal_.can.receive(f)) {
    ++n;
    ++diag_.rx_frames;
    can::Message m;
    const can::Status st = can::decode(f, m);
    if (st != can::Status::Ok) {
      ++diag_.rx_rejected[static_cast<std::uint8_t>(st)];
      continue;
    }
    dispatch(m, now);
  }
  if (n == kMaxRxFramesPerStep) ++diag_.rx_backlog;
}

void AgentController::dispatch(const can::Message& m, hal::Tick now) {
  if (m.type == can::MessageType::Sync) {
    ++diag_.rx_not_for_agents;  // lockstep is the HAL's business, not the controller's
    return;
  }
  if (m.sender == cfg_.id) {
    ++diag_.rx_own_id;  // another node using our ID, or a reflected frame
    return;
  }
  if (m.sender < 1 || m.sender > cfg_.agent_count) {
    ++diag_.rx_foreign_id;
    return;
  }
  NeighbourTable::Stream stream = NeighbourTable::kPose;
  switch (m.type) {
    case can::MessageType::AgentPose:
      stream = NeighbourTable::kPose;
      break;
    case can::MessageType::AgentMotion:
      stream = NeighbourTable::kMotion;
      break;
    case can::MessageType::Heartbeat:
      stream = NeighbourTable::kHeartbeat;
      break;
    case can::MessageType::ReshapeCommand:
      stream = NeighbourTable::kReshape;
      break;
    case can::MessageType::ObstacleReport:
      stream = NeighbourTable::kObstacle;
      break;
    case can::MessageType::GapReport:
      stream = NeighbourTable::kGap;
      break;
    case can::MessageType::SlotAssignment:
      stream = NeighbourTable::kSlot;
      break;
    case can::MessageType::Sync:
      return;
  }
  if (!table_.accept_sequence(m.sender, stream, m.counter, diag_.rx_lost, diag_.rx_resync)) {
    ++diag_.rx_repeated;
    return;
  }
  ++diag_.rx_accepted;
  switch (m.type) {
    case can::MessageType::AgentPose:
      table_.on_pose(m.sender, m.pose, now);
      break;
    case can::MessageType::AgentMotion:
      table_.on_motion(m.sender, m.motion, now);
      break;
    case can::MessageType::Heartbeat:
      table_.on_heartbeat(m.sender, m.heartbeat, now);
      break;
    case can::MessageType::ReshapeCommand:
      if (m.sender == 1 && cfg_.algorithm == Algorithm::Dfrpsr) {
        // The leader's decision reaches followers before their own sensors see the obstacle.
        commanded_.reshape_case = m.reshape.reshape_case;
        commanded_.merge = m.reshape.merge;
        commanded_.heading_rad = m.reshape.heading_deg * fm::kRadPerDeg;
        nav_.adopt(commanded_);
      }
      break;
    case can::MessageType::ObstacleReport:
    case can::MessageType::GapReport:
    case can::MessageType::SlotAssignment:
      break;  // used by the DFRPSR reshaping and Turn-Back (next issue)
    case can::MessageType::Sync:
      break;
  }
}

// --- control -------------------------------------------------------------------------------

bool AgentController::leader_pose(hal::Tick now, SwarmPose& out) const {
  if (cfg_.id == 1) {
    out = {{fix_.x_m, fix_.y_m}, fix_.heading_rad, fix_.valid};
    return fix_.valid;
  }
  NeighbourState s;
  if (!table_.state(1, now, cfg_.state_stale_after_ticks, dt_s(), s)) {
    out.known = false;
    return false;
  }
  out = {s.position, s.heading_rad, true};
  return true;
}

Shape AgentController::current_shape(hal::Tick now) const {
  Shape shape;
  for (std::uint8_t id = 1; id <= cfg_.agent_count && id <= kMaxAgents; ++id) {
    if (id == cfg_.id) {
      if (fix_.valid) shape.set(id, fix_.x_m, fix_.y_m);
      continue;
    }
    NeighbourState s;
    if (table_.state(id, now, cfg_.state_stale_after_ticks, dt_s(), s)) {
      shape.set(id, s.position.x, s.position.y);
    }
  }
  return shape;
}

void AgentController::control(hal::Tick now) {
  if (!fix_.valid) {
    ++diag_.localization_invalid;
    status_.mode = can::Mode::Standby;
    status_.setpoint = {0.0f, 0.0f, fix_.heading_rad};  // hold position until we know where we are
    hal_.motion.command(status_.setpoint);
    return;
  }
  const DetectionParams dp{0.0f, 3.0f, cfg_.safe_dist_m};
  detection_ = detect_obstacles(scan_, dp);
  SwarmPose leader;
  leader_pose(now, leader);
  nav_.step(detection_, fix_.heading_rad, leader, current_shape(now), cfg_);

  if (cfg_.id == 1) {
    fly_route(now);
  } else {
    fly_slot(now);
  }
  hal_.motion.command(status_.setpoint);
}

void AgentController::fly_route(hal::Tick now) {
  status_.role = can::Role::Leader;
  status_.leader = 0;
  status_.slot = 1;
  status_.mode = nav_.psr() ? can::Mode::Reshape : can::Mode::Formation;
  // Advance past every waypoint already within reach.
  while (status_.waypoint < cfg_.route_length) {
    const Point w = cfg_.route[status_.waypoint];
    if (fm::hypot(w.x - fix_.x_m, w.y - fix_.y_m) > cfg_.waypoint_radius_m) break;
    ++status_.waypoint;
  }
  if (status_.waypoint >= cfg_.route_length) {
    status_.route_done = true;
    status_.target_valid = false;
    status_.setpoint = {0.0f, 0.0f, fix_.heading_rad};  // destination reached: hover
    return;
  }
  const Point w = cfg_.route[status_.waypoint];
  status_.target = w;
  status_.target_valid = true;
  const float dx = w.x - fix_.x_m;
  const float dy = w.y - fix_.y_m;
  const float d = fm::hypot(dx, dy);
  // Constant ground speed (the paper's assumption), slowing only for the final waypoint.
  float speed = cfg_.cruise_speed_mps;
  if (status_.waypoint + 1u == cfg_.route_length) speed = fm::min(speed, 0.5f * d);
  Point v{dx / d * speed, dy / d * speed};
  keep_separation(now, v);
  v = limit(v, cfg_.max_speed_mps);
  status_.setpoint = {v.x, v.y, fm::atan2(dy, dx)};
}

void AgentController::fly_slot(hal::Tick now) {
  status_.role = can::Role::Follower;
  status_.slot = cfg_.id;
  status_.mode = nav_.psr() ? can::Mode::Reshape : can::Mode::Formation;
  // Hold the slot one spacing behind the immediate leader on the leg (d21, d31, d42, ...);
  // if its state is not available, hold the slot relative to the swarm leader instead.
  const std::uint8_t ahead = immediate_leader_slot(status_.slot);
  NeighbourState ref;
  Offset offset = offset_from_immediate_leader(status_.slot, cfg_.v);
  can::NodeId followed = ahead;
  if (!table_.state(ahead, now, cfg_.state_stale_after_ticks, dt_s(), ref)) {
    followed = 1;
    offset = slot_offset(status_.slot, cfg_.v);
    if (!table_.state(1, now, cfg_.state_stale_after_ticks, dt_s(), ref)) {
      // Before the first leader broadcast we are waiting (Standby); after it, lost (Failsafe).
      if (had_reference_) ++diag_.leader_lost;
      status_.mode = had_reference_ ? can::Mode::Failsafe : can::Mode::Standby;
      status_.leader = 0;
      status_.target_valid = false;
      status_.setpoint = {0.0f, 0.0f, fix_.heading_rad};  // no reference: hover in place
      return;
    }
  }
  had_reference_ = true;
  status_.leader = followed;
  const Point o = rotate(offset, ref.heading_rad);
  status_.target = {ref.position.x + o.x, ref.position.y + o.y};
  status_.target_valid = true;
  // Leader's velocity as feed-forward plus a proportional pull onto the slot.
  Point v{ref.velocity.x + cfg_.slot_gain_per_s * (status_.target.x - fix_.x_m),
          ref.velocity.y + cfg_.slot_gain_per_s * (status_.target.y - fix_.y_m)};
  keep_separation(now, v);
  v = limit(v, cfg_.max_speed_mps);
  const float speed = fm::hypot(v.x, v.y);
  const float heading = speed > 0.2f ? fm::atan2(v.y, v.x) : ref.heading_rad;
  status_.setpoint = {v.x, v.y, heading};
}

// Always-on separation layer: inside separation_m of another agent, push straight away from
// it, harder the closer it is. Acts on the broadcast states of all neighbours.
void AgentController::keep_separation(hal::Tick now, Point& v) {
  for (std::uint8_t id = 1; id <= cfg_.agent_count && id <= kMaxAgents; ++id) {
    if (id == cfg_.id) continue;
    NeighbourState s;
    if (!table_.state(id, now, cfg_.state_stale_after_ticks, dt_s(), s)) {
      continue;
    }
    const float dx = fix_.x_m - s.position.x;
    const float dy = fix_.y_m - s.position.y;
    const float d = fm::hypot(dx, dy);
    if (d >= cfg_.separation_m || d <= 1.0e-3f) continue;
    const float push = cfg_.separation_gain_per_s * (cfg_.separation_m - d);
    v.x += dx / d * push;
    v.y += dy / d * push;
  }
}

// --- transmitting --------------------------------------------------------------------------

template <typename M>
void AgentController::send(const M& message, std::uint8_t& counter) {
  can::Frame f;
  const can::Status st = can::encode(message, cfg_.id, counter, f);
  if (st != can::Status::Ok) {
    ++diag_.encode_errors;
    return;
  }
  counter = static_cast<std::uint8_t>((counter + 1u) & 0x0Fu);
  if (hal_.can.send(f)) {
    ++diag_.tx_frames;
  } else {
    ++diag_.tx_refused;
  }
}

void AgentController::broadcast(hal::Tick now) {
  const auto phase = static_cast<std::uint16_t>(cfg_.id);
  if (rate_due(now, cfg_.state_period_ticks, phase)) {
    if (fix_.valid) {
      send(can::AgentPose{fix_.x_m, fix_.y_m, fix_.heading_rad * kDegPerRad}, counters_.pose);
    }
    send(can::AgentMotion{fix_.vx_mps, fix_.vy_mps, status_.mode, status_.role, status_.leader,
                          status_.slot},
         counters_.motion);
    if (cfg_.id == 1 && cfg_.algorithm == Algorithm::Dfrpsr &&
        (detection_.obs_flag || nav_.psr())) {
      const Detection& d = detection_;
      if (d.obs_flag) {
        send(can::ObstacleReport{d.count > 15 ? std::uint8_t{15} : d.count,
                                 fm::min(d.nearest_m, 204.75f),
                                 d.obstacles[d.count - 1u].left_edge_rad * kDegPerRad,
                                 d.obstacles[0].right_edge_rad * kDegPerRad,
                                 d.obs_ang_rad * kDegPerRad},
             counters_.obstacle);
      }
      if (d.obs_flag && d.has_gap) {
        const Point c = rotate({d.gap.centre.x, d.gap.centre.y}, fix_.heading_rad);
        send(can::GapReport{fix_.x_m + c.x, fix_.y_m + c.y, fm::min(d.gap.width_m, 102.375f)},
             counters_.gap);
      }
      const ReshapeDecision& r = nav_.decision();
      send(can::ReshapeCommand{reshape_epoch_, r.reshape_case, r.merge,
                               nav_.psr() ? can::Phase::Reshape : can::Phase::Formation,
                               fm::min(cfg_.queue_spacing_m, 25.5f), r.heading_rad * kDegPerRad},
           counters_.reshape);
    }
  }
  if (rate_due(now, cfg_.heartbeat_period_ticks, phase)) {
    const std::uint64_t up_us =
        static_cast<std::uint64_t>(now - boot_tick_) * hal_.clock.tick_period_us();
    std::uint8_t health = 0;
    if (fix_.valid) health |= can::kHealthLocalization;
    if (scan_.valid) health |= can::kHealthRangeSensor;
    const hal::CanCounters cc = hal_.can.counters();
    if (cc.bus_errors != 0 || cc.rx_dropped != 0 || cc.tx_dropped != 0)
      health |= can::kHealthCanErrors;
    if (diag_.overruns != 0) health |= can::kHealthOverrun;
    if (diag_.leader_lost != 0) health |= can::kHealthNeighbourLost;
    send(can::Heartbeat{static_cast<std::uint32_t>(up_us / 1000000u), health, status_.mode,
                        saturate8(diag_.rejected_total())},
         counters_.heartbeat);
  }
}

}  // namespace swarm::fw
