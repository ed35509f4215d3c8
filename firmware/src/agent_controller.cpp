#include "firmware/agent_controller.hpp"

#include "firmware/fmath.hpp"
#include "firmware/formation.hpp"

namespace swarm::fw {
namespace {

constexpr float kDegPerRad = fm::kDegPerRad;

Point limit(Point v, float max_speed) {
  const float speed = fm::hypot(v.x, v.y);
  if (speed <= max_speed || speed <= 0.0f) return v;
  const float k = max_speed / speed;
  return {v.x * k, v.y * k};
}

std::uint8_t saturate8(std::uint32_t v) {
  return v > 255u ? std::uint8_t{255} : static_cast<std::uint8_t>(v);
}

NeighbourTable::Stream stream_of(can::MessageType t) {
  switch (t) {
    case can::MessageType::AgentPose:
      return NeighbourTable::kPose;
    case can::MessageType::AgentMotion:
      return NeighbourTable::kMotion;
    case can::MessageType::Heartbeat:
      return NeighbourTable::kHeartbeat;
    case can::MessageType::ReshapeCommand:
      return NeighbourTable::kReshape;
    case can::MessageType::ObstacleReport:
      return NeighbourTable::kObstacle;
    case can::MessageType::GapReport:
      return NeighbourTable::kGap;
    case can::MessageType::SlotAssignment:
      return NeighbourTable::kSlot;
    case can::MessageType::Sync:
      break;
  }
  return NeighbourTable::kStreamCount;
}

}  // namespace

AgentController::AgentController(const AgentConfig& config, hal::Hal hal)
    : cfg_(config), hal_(hal) {
  slots_.reset(cfg_.agent_count);
  queue_slots_ = slots_;
  members_.reset(cfg_.agent_count);
  status_.slot = slots_.slot_of(cfg_.id);
  status_.role = cfg_.id == 1 ? can::Role::Leader : can::Role::Follower;
  fix_filter_.configure(cfg_.fix_sigma_m, cfg_.fix_velocity_sigma_mps, dt_s());
}

float AgentController::dt_s() const {
  return static_cast<float>(hal_.clock.tick_period_us()) * 1.0e-6f;
}

bool AgentController::neighbour(can::NodeId id, hal::Tick now, NeighbourState& out) const {
  return table_.state(id, now, cfg_.state_stale_after_ticks, dt_s(), out);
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
  members_.update(table_, cfg_.id, now, boot_tick_, cfg_.offline_after_ticks);
  fix_ = fix_filter_.update(hal_.localization.read());
  hal_.range.read(scan_);
  if (!fix_.valid) {
    ++diag_.localization_invalid;
    status_.mode = can::Mode::Standby;
    status_.setpoint = {0.0f, 0.0f, fix_.heading_rad};  // hold until we know where we are
    hal_.motion.command(status_.setpoint);
  } else {
    detection_ = detect_obstacles(
        scan_, DetectionParams{cfg_.detection_range_m, cfg_.obstacle_split_m, cfg_.safe_dist_m});
    if (cfg_.id == 1) {
      lead(now);
    } else {
      follow(now);
    }
  }
  status_.phase = phase_;
  status_.epoch = epoch_;
  status_.slot = slots_.slot_of(cfg_.id);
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
  if (!table_.accept_sequence(m.sender, stream_of(m.type), m.counter, diag_.rx_lost,
                              diag_.rx_resync)) {
    ++diag_.rx_repeated;
    return;
  }
  ++diag_.rx_accepted;
  table_.on_frame(m.sender, now);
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
      if (m.sender == 1) on_reshape_command(m.reshape);
      break;
    case can::MessageType::SlotAssignment:
      if (m.sender == 1) on_slot_assignment(m.slot);
      break;
    case can::MessageType::GapReport:
      if (m.sender == 1) {
        gap_centre_ = {m.gap.centre_x_m, m.gap.centre_y_m};
        has_gap_centre_ = true;
      }
      break;
    case can::MessageType::ObstacleReport:
      break;  // informative: the ReshapeCommand carries what followers act on
    case can::MessageType::Sync:
      break;
  }
}

// The leader's word on the swarm's phase. Followers start reshaping on it before their own
// sensors see the obstacle.
void AgentController::on_reshape_command(const can::ReshapeCommand& m) {
  if (cfg_.id == 1 || cfg_.algorithm != Algorithm::Dfrpsr) return;
  const bool new_episode = m.epoch != epoch_;
  if (new_episode) {
    epoch_ = m.epoch;
    queue_slots_ = slots_;  // a Turn-Back of this episode must not reorder the queue
    assignment_applied_ = false;
    has_gap_centre_ = false;
    emerged_ = false;
    nav_.finish();
  }
  if (m.phase == can::Phase::Formation) {
    if (nav_.psr()) nav_.finish();
    phase_ = can::Phase::Formation;
    return;
  }
  if (!new_episode && phase_ == can::Phase::TurnBack && m.phase == can::Phase::Reshape) {
    // The episode goes on through another gap: back into the queue, and Turn-Back after it
    // with the assignment that comes then.
    assignment_applied_ = false;
    emerged_ = false;
  }
  nav_.adopt(ReshapeDecision{m.reshape_case, m.merge, m.heading_deg * fm::kRadPerDeg});
  phase_ = m.phase;
}

void AgentController::on_slot_assignment(const can::SlotAssignment& m) {
  if (cfg_.id == 1 || m.epoch != epoch_ || m.agent_count != cfg_.agent_count) return;
  if (collector_.add(m.epoch, m.agent, m.slot, m.agent_count) &&
      slots_.assign(collector_.slots(), collector_.count())) {
    assignment_applied_ = true;
  }
}

// --- shared by leader and followers --------------------------------------------------------

bool AgentController::leader_pose(hal::Tick now, SwarmPose& out) const {
  if (cfg_.id == 1) {
    out = {{fix_.x_m, fix_.y_m}, fix_.heading_rad, fix_.valid};
    return fix_.valid;
  }
  NeighbourState s;
  if (!neighbour(1, now, s)) {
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
    if (neighbour(id, now, s)) shape.set(id, s.position.x, s.position.y);
  }
  return shape;
}

// Every velocity leaves through here: obstacle avoidance on our own scan picks the direction
// (always on), then the safety layer (safe_velocity.hpp) gives the velocity flown: the one
// closest to avoidance's that can still stop short of every obstacle and every neighbour,
// all constraints solved at once, within the vehicle's speed.
void AgentController::finish_velocity(hal::Tick now, Point v, float heading_if_slow,
                                      bool hold_heading) {
  // What the layers below reason about is a velocity the vehicle can fly: a slot far away
  // asks for tens of m/s (gain times error), and the avoidance corridor (3 s ahead at that
  // speed) would reach far beyond the sensor.
  v = limit(v, cfg_.max_speed_mps);
  struct Near {
    Point offset;
    Point velocity;
    float distance;
    float age_s;
    bool reciprocal;  // it runs this layer too (not hovering in standby or failsafe)
  };
  std::array<Near, kMaxAgents> near{};
  std::size_t n_near = 0;
  for (std::uint8_t id = 1; id <= cfg_.agent_count && id <= kMaxAgents; ++id) {
    if (id == cfg_.id) continue;
    NeighbourState s;
    if (!neighbour(id, now, s)) continue;
    const Point off{s.position.x - fix_.x_m, s.position.y - fix_.y_m};
    const float d = fm::hypot(off.x, off.y);
    if (d >= cfg_.neighbour_reach_m || d <= 1.0e-3f) continue;
    const bool reciprocal = s.mode != can::Mode::Standby && s.mode != can::Mode::Failsafe;
    near[n_near++] = {off, s.velocity, d, s.age_s, reciprocal};
  }
  // Neighbours close by are obstacles to avoidance's corridor, so a dodge never aims at one.
  std::array<Point, kMaxAgents> close{};
  std::size_t n_close = 0;
  for (std::size_t i = 0; i < n_near; ++i) {
    if (near[i].distance < 2.0f * cfg_.separation_m) close[n_close++] = near[i].offset;
  }
  AvoidParams ap;
  ap.corridor_half_width_m = cfg_.avoid_half_width_m;
  const AvoidResult a =
      avoid_obstacles(scan_, fix_.heading_rad, v, ap, avoid_state_, close.data(), n_close);
  status_.avoiding = a.active;

  // The safety layer. Braking is planned with half the vehicle's acceleration (the rest is
  // for the manoeuvre and what the plan does not know); the command takes effect from the
  // next tick. Obstacles (hard): every return of our own scan, a corridor half-width short.
  const float dt = dt_s();
  const float brake = 0.5f * cfg_.max_accel_mps2;
  VelocityConstraints safe;
  add_obstacle_constraints(scan_, fix_.heading_rad, cfg_.avoid_half_width_m, brake, dt,
                           cfg_.max_speed_mps, safe);
  // Neighbours (soft): towards each, the pair may close no faster than it could still stop
  // before the separation distance plus a margin (position errors). Its state is age_s old:
  // since then it may have moved up to a t^2 / 2 off its extrapolation and changed its
  // velocity by up to a t, both taken off what is allowed. Inside the separation distance the
  // pair must open up. A neighbour that runs this layer too takes half of the correction
  // (reciprocal, as in ORCA): our velocity towards it may exceed the mean of the two current
  // velocities by half the allowed closing. (Taking it all, each agent must also flee a
  // neighbour closing in from behind: in a file of agents the constraints then contradict each
  // other.) A hovering one (standby, failsafe) does nothing: we take all of it.
  const float margin = 1.0f;
  const Point own{fix_.vx_mps, fix_.vy_mps};
  for (std::size_t i = 0; i < n_near; ++i) {
    const Near& nb = near[i];
    const Point n{nb.offset.x / nb.distance, nb.offset.y / nb.distance};
    const float t = nb.age_s;
    const float room =
        nb.distance - cfg_.separation_m - margin - 0.5f * cfg_.max_accel_mps2 * t * t;
    float allowed =
        room > 0.0f ? closing_speed_limit(room, brake, dt)
                    : -cfg_.separation_gain_per_s * fm::max(0.0f, cfg_.separation_m - nb.distance);
    allowed -= cfg_.max_accel_mps2 * t;
    const float theirs = nb.velocity.x * n.x + nb.velocity.y * n.y;
    const float bound =
        nb.reciprocal ? 0.5f * (own.x * n.x + own.y * n.y + theirs + allowed) : theirs + allowed;
    if (bound < cfg_.max_speed_mps) safe.add_soft(n, bound);  // else no velocity breaks it
  }
  const VelocityConstraints::Result r = safe.solve(a.velocity, cfg_.max_speed_mps);
  if (!r.feasible) ++diag_.separation_infeasible;
  v = r.velocity;
  const float speed = fm::hypot(v.x, v.y);
  const bool along = speed > 0.2f && !(hold_heading && !status_.avoiding);
  status_.setpoint = {v.x, v.y, along ? fm::atan2(v.y, v.x) : heading_if_slow};
  hal_.motion.command(status_.setpoint);
}

// --- transmitting --------------------------------------------------------------------------

template <typename M>
bool AgentController::send(const M& message, std::uint8_t& counter) {
  can::Frame f;
  const can::Status st = can::encode(message, cfg_.id, counter, f);
  if (st != can::Status::Ok) {
    ++diag_.encode_errors;
    return false;
  }
  counter = static_cast<std::uint8_t>((counter + 1u) & 0x0Fu);
  if (!hal_.can.send(f)) {
    ++diag_.tx_refused;
    return false;
  }
  ++diag_.tx_frames;
  return true;
}

void AgentController::send_slot_assignments() {
  const std::uint8_t n = cfg_.agent_count;
  for (std::uint8_t k = 0; k < cfg_.slot_frames_per_tick && assignment_frames_left_ > 0; ++k) {
    const auto agent = static_cast<can::NodeId>(assignment_cursor_ % n + 1u);
    assignment_cursor_ = static_cast<std::uint8_t>((assignment_cursor_ + 1u) % n);
    send(can::SlotAssignment{epoch_, agent, slots_.slot_of(agent), n}, counters_.slot);
    --assignment_frames_left_;
  }
}

void AgentController::broadcast(hal::Tick now) {
  const auto phase = static_cast<std::uint16_t>(cfg_.id);
  const bool leader = cfg_.id == 1 && cfg_.algorithm == Algorithm::Dfrpsr;
  if (leader) send_slot_assignments();
  if (rate_due(now, cfg_.state_period_ticks, phase)) {
    if (fix_.valid) {
      send(can::AgentPose{fix_.x_m, fix_.y_m, fix_.heading_rad * kDegPerRad}, counters_.pose);
    }
    send(can::AgentMotion{fix_.vx_mps, fix_.vy_mps, status_.mode, status_.role, status_.leader,
                          status_.slot},
         counters_.motion);
    if (leader) {
      const Detection& d = detection_;
      if (d.obs_flag) {
        send(can::ObstacleReport{d.count > 15 ? std::uint8_t{15} : d.count,
                                 fm::min(d.nearest_m, 204.75f),
                                 d.obstacles[d.count - 1u].left_edge_rad * kDegPerRad,
                                 d.obstacles[0].right_edge_rad * kDegPerRad,
                                 d.obs_ang_rad * kDegPerRad},
             counters_.obstacle);
      }
      if (gap_.latched && phase_ != can::Phase::Formation) {
        send(can::GapReport{gap_.centre.x, gap_.centre.y, fm::min(gap_.width_m, 102.375f)},
             counters_.gap);
      }
      // Every period while an episode lasts (a follower that missed one frame is right again
      // 100 ms later), and for a second after it ended.
      if (phase_ != can::Phase::Formation || formation_announce_ > 0) {
        if (phase_ == can::Phase::Formation) --formation_announce_;
        const ReshapeDecision& r = nav_.decision();
        send(can::ReshapeCommand{epoch_, r.reshape_case, r.merge, phase_,
                                 fm::min(cfg_.queue_spacing_m, 25.5f), r.heading_rad * kDegPerRad},
             counters_.reshape);
      }
    }
  }
  if (rate_due(now, cfg_.heartbeat_period_ticks, phase)) {
    const std::uint64_t up_us =
        static_cast<std::uint64_t>(now - boot_tick_) * hal_.clock.tick_period_us();
    std::uint8_t health = 0;
    if (fix_.valid) health |= can::kHealthLocalization;
    if (scan_.valid) health |= can::kHealthRangeSensor;
    const hal::CanCounters cc = hal_.can.counters();
    if (cc.bus_errors != 0 || cc.rx_dropped != 0 || cc.tx_dropped != 0) {
      health |= can::kHealthCanErrors;
    }
    if (diag_.overruns != 0) health |= can::kHealthOverrun;
    if (diag_.leader_lost != 0) health |= can::kHealthNeighbourLost;
    // Uptime saturates at the field's maximum (about 12 days) rather than stop the heartbeat.
    constexpr std::uint64_t kMaxUptime = 1048575u;
    const std::uint64_t up_s = up_us / 1000000u;
    send(can::Heartbeat{static_cast<std::uint32_t>(up_s < kMaxUptime ? up_s : kMaxUptime), health,
                        status_.mode, saturate8(diag_.rejected_total())},
         counters_.heartbeat);
  }
}

}  // namespace swarm::fw
