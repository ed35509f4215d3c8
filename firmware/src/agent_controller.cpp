#include "firmware/agent_controller.hpp"

#include "firmware/held_vehicles.hpp"
#include "firmware/registration_share.hpp"

namespace swarm::fw {

AgentController::AgentController(const AgentConfig& config, hal::Hal hal, FrameSecurity* security)
    : cfg_(config),
      hal_(hal),
      security_(security),
      link_(cfg_.agent_count, security),
      swarm_(cfg_) {
  status_.slot = swarm_.slots().slot_of(cfg_.id);
  status_.role = swarm_.leads(cfg_.id) ? can::Role::Leader : can::Role::Follower;
  sense_.configure(cfg_.fix_sigma_m, cfg_.fix_velocity_sigma_mps, dt_s());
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

  // Link: the others and the leader's words.
  const std::uint32_t authentic_before = authentic_frames();
  link_.receive(hal_.can, now, cfg_, swarm_, diag_);
  step_authentic_frames_ = authentic_frames() - authentic_before;
  link_.update_membership(cfg_.id, now, boot_tick_, cfg_.offline_after_ticks);
  // An agent that hears nobody cannot tell a lost leader from a lost bus: it elects nobody
  // (electing itself would leave every agent leading itself when the bus comes back).
  const bool silent = bus_silent(now);
  if (!silent) elect(now);
  // Sense.
  const SensorFrame& in = sense_.read(hal_.localization, hal_.range);
  // Agents unheard past the membership timeout are vehicles in the obstacle picture.
  draw_held_vehicles(sense_.scan(), in.fix, link_.neighbours(), link_.membership(), cfg_.id, cfg_);
  // Whole corrections where somebody near may not hear us (SwarmState::unheard, rival_heard).
  safety_.take_whole_correction(swarm_.unheard() || swarm_.rival_heard());
  const NeighbourView others = link_.view(now, cfg_.state_stale_after_ticks, dt_s());

  // Detect, plan, safety. Failsafe reasons in their order (can::FailsafeReason); the ID
  // conflict that FrameSecurity holds goes first here once the link opens frames with it.
  const can::FailsafeReason before = status_.failsafe;
  status_.failsafe = can::FailsafeReason::None;
  Announcements announce;
  if (!in.fix.valid) {
    ++diag_.localization_invalid;
    status_.mode = had_fix_ ? can::Mode::Failsafe : can::Mode::Standby;
    if (had_fix_) {
      status_.failsafe =
          silent ? can::FailsafeReason::BusSilent : can::FailsafeReason::LocalizationInvalid;
    }
    status_.setpoint = {0.0f, 0.0f, in.fix.heading_rad};  // hold until we know where we are
  } else if (silent) {
    had_fix_ = true;
    detection_ = detect_obstacles(
        in.scan, DetectionParams{cfg_.detection_range_m, cfg_.obstacle_split_m, cfg_.safe_dist_m});
    hold(in, others, can::FailsafeReason::BusSilent);
  } else {
    had_fix_ = true;
    detection_ = detect_obstacles(
        in.scan, DetectionParams{cfg_.detection_range_m, cfg_.obstacle_split_m, cfg_.safe_dist_m});
    if (swarm_.leads(cfg_.id)) {
      announce = lead(in, others);
    } else {
      follow(in, others);
    }
  }
  count_failsafe(before);
  // Command: the one motion setpoint of the step.
  hal_.motion.command(status_.setpoint);

  status_.phase = swarm_.phase();
  status_.epoch = swarm_.epoch();
  status_.slot = swarm_.slots().slot_of(cfg_.id);
  // Broadcast.
  broadcast_.send(
      hal_.can,
      BroadcastInputs{now, boot_tick_, hal_.clock.tick_period_us(), in.fix, in.scan.valid, status_,
                      detection_, leader_.passage().gap(), swarm_, announce},
      cfg_, diag_);
}

// Leader election on what this step heard (swarm_state.hpp has the rule).
void AgentController::elect(hal::Tick now) {
  const Membership& members = link_.membership();
  const NeighbourTable& table = link_.neighbours();
  // In locals: the sets' stores (bytes) could alias cfg_ and would reload it each ID.
  const can::NodeId self = cfg_.id;
  const std::uint8_t top =
      cfg_.agent_count > kMaxAgents ? static_cast<std::uint8_t>(kMaxAgents) : cfg_.agent_count;
  // Members whose last Heartbeat names this agent leader: they hear it. Only a leader's
  // election reads them (rule 3); a follower's leaves the set empty.
  AgentSet followers{};
  if (swarm_.leads(self)) {
    const std::uint16_t within = cfg_.offline_after_ticks;
    for (std::uint8_t id = 1; id <= top; ++id) {
      followers[id] = id != self && members.member(id) && table.names_leader(id, self, now, within);
    }
  }
  // The claimants: every ID whose last AgentMotion claims the lead (elect() takes the members
  // other than this agent among them).
  switch (
      swarm_.elect(members.members(), table.claimants(), cfg_.agent_count, cfg_.id, followers)) {
    case SwarmState::LeaderChange::Elected:
      ++diag_.leader_elections;
      break;
    case SwarmState::LeaderChange::Yielded:
      ++diag_.leader_yields;
      break;
    case SwarmState::LeaderChange::None:
      break;
  }
}

bool AgentController::bus_silent(hal::Tick now) {
  // The link puts only other agents' frames (1..agent_count, not our own ID) in the table.
  const bool heard = link_.neighbours().heard_any(now, cfg_.state_stale_after_ticks);
  heard_swarm_ = heard_swarm_ || heard;
  // Trouble on the bus: a frame we could not use (a babbler's), or one of ours refused (our
  // controller in bus-off; a lone node on a real bus, whose frames nobody acknowledges).
  const std::uint32_t trouble = diag_.rejected_total() + diag_.tx_refused;
  if (trouble != trouble_count_) {
    trouble_count_ = trouble;
    trouble_tick_ = now;
  }
  if (!heard_swarm_ || heard) return false;
  // The last survivor: nobody heard for offline_after while the bus took every frame of ours
  // and brought none we could not use: the others are gone, not the bus. It is not silent:
  // membership has only itself, it elects itself and flies the mission alone.
  const bool alone = !link_.neighbours().heard_any(now, cfg_.offline_after_ticks) &&
                     now - trouble_tick_ >= cfg_.offline_after_ticks;
  return !alone;
}

void AgentController::hold(const SensorFrame& in, const NeighbourView& others,
                           can::FailsafeReason reason) {
  if (!swarm_.leads(cfg_.id)) status_.leader = 0;
  status_.target_valid = false;
  fly(in, others, VelocityRequest{Point{0.0f, 0.0f}, in.fix.heading_rad, true},
      can::Mode::Failsafe);
  status_.mode = can::Mode::Failsafe;
  status_.failsafe = reason;
}

void AgentController::count_failsafe(can::FailsafeReason before) {
  const auto r = static_cast<std::size_t>(status_.failsafe);
  if (status_.failsafe == can::FailsafeReason::None || r >= can::kFailsafeReasonCount) return;
  ++diag_.failsafe_steps[r];
  if (status_.failsafe != before) ++diag_.failsafe_entries[r];
}

Announcements AgentController::lead(const SensorFrame& in, const NeighbourView& others) {
  status_.role = can::Role::Leader;
  status_.leader = 0;
  if (swarm_.take_over_due()) {
    leader_.take_over(in.fix, swarm_, cfg_);
    ++diag_.leader_take_overs;
  }
  LeaderPlan p;
  if (step_authentic_frames_ == 0) {
    p = leader_.plan(in.fix, in.scan, detection_, others, link_.membership(), swarm_, cfg_);
  } else {
    // Keyed: the frames' tags were paid out of the registration's share of this step.
    AgentConfig step_cfg = cfg_;
    step_cfg.registration_work_per_step = registration_share(cfg_, step_authentic_frames_);
    p = leader_.plan(in.fix, in.scan, detection_, others, link_.membership(), swarm_, step_cfg);
  }
  if (p.freeze_registered) link_.freeze_registered();
  diag_.encode_errors += p.tables_rejected;
  if (p.target_valid) status_.target = p.target;
  status_.target_valid = p.target_valid;
  status_.waypoint = leader_.route().waypoint();
  status_.route_done = leader_.route().done();
  fly(in, others, p.request, p.mode);
  return p.announce;
}

void AgentController::follow(const SensorFrame& in, const NeighbourView& others) {
  status_.role = can::Role::Follower;
  const FollowerPlan p =
      follower_.plan(in.fix, detection_, others, link_.membership(), swarm_, cfg_);
  if (!p.ok) {
    if (p.mode == can::Mode::Failsafe) {
      ++diag_.leader_lost;
      hold(in, others, can::FailsafeReason::LeaderLost);
      return;
    }
    status_.mode = p.mode;  // Standby: waiting for the leader's first broadcast, hovering
    status_.leader = 0;
    status_.target_valid = false;
    status_.setpoint = {0.0f, 0.0f, in.fix.heading_rad};
    return;
  }
  status_.leader = p.leader;
  status_.target = p.target;
  status_.target_valid = true;
  // Through Turn-Back too: the queue turns back as each agent emerges from the passage.
  // Every passage reported in the episode (ReportedPassages), not only the last one.
  if (swarm_.phase() == can::Phase::Formation || swarm_.epoch() != reported_epoch_) {
    reported_.clear();
    reported_epoch_ = swarm_.epoch();
  }
  if (cfg_.algorithm == Algorithm::Dfrpsr && swarm_.phase() != can::Phase::Formation &&
      swarm_.decision().reshape_case == can::ReshapeCase::Gap && swarm_.has_gap_centre()) {
    reported_.note(swarm_.gap_centre(), cfg_);
    diag_.reported_passages_dropped = reported_.overwritten;
    reported_.mark(detection_, in.fix, cfg_);
  }
  fly(in, others, p.request, p.mode);
}

// Safety and the status of a planned step: the velocity the safety filter gives, and the
// mode the planner asked for unless avoidance changed the velocity.
void AgentController::fly(const SensorFrame& in, const NeighbourView& others,
                          const VelocityRequest& request, can::Mode planned) {
  const SafeCommand c =
      safety_.filter(request, in.fix, sense_.scan(), detection_, others, cfg_.id, cfg_);
  if (c.infeasible) ++diag_.separation_infeasible;
  status_.setpoint = c.setpoint;
  status_.avoiding = c.avoiding;
  const bool dfrpsr = cfg_.algorithm == Algorithm::Dfrpsr;
  status_.mode = c.avoiding ? (dfrpsr ? can::Mode::Avoidance : can::Mode::SenseAvoid) : planned;
}

}  // namespace swarm::fw
