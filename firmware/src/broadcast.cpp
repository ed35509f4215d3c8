#include "firmware/broadcast.hpp"

#include "firmware/fmath.hpp"
#include "firmware/rate_group.hpp"

namespace swarm::fw {
namespace {

constexpr float kDegPerRad = fm::kDegPerRad;

std::uint8_t saturate8(std::uint32_t v) {
  return v > 255u ? std::uint8_t{255} : static_cast<std::uint8_t>(v);
}

}  // namespace

template <typename M>
bool Broadcast::send_one(hal::CanPort& can, const M& message, std::uint8_t& counter,
                         can::NodeId self, Diagnostics& diag) {
  can::Frame f;
  const can::Status st = can::encode(message, self, counter, f);
  if (st != can::Status::Ok) {
    ++diag.encode_errors;
    return false;
  }
  counter = static_cast<std::uint8_t>((counter + 1u) & 0x0Fu);
  can::WireFrame w = f;
  if (security_ != nullptr) {
    const SealResult sealed = security_->seal(f, now_, w);
    if (sealed != SealResult::Secured && sealed != SealResult::Unsecured) {
      ++diag.tx_unsealed;
      return false;
    }
  }
  if (!can.send(w)) {
    ++diag.tx_refused;
    return false;
  }
  ++diag.tx_frames;
  return true;
}

void Broadcast::send_slot_assignments(hal::CanPort& can, const SwarmState& swarm,
                                      const AgentConfig& cfg, Diagnostics& diag) {
  const std::uint8_t n = cfg.agent_count;
  for (std::uint8_t k = 0; k < cfg.slot_frames_per_tick && assignment_frames_left_ > 0; ++k) {
    const auto agent = static_cast<can::NodeId>(assignment_cursor_ % n + 1u);
    assignment_cursor_ = static_cast<std::uint8_t>((assignment_cursor_ + 1u) % n);
    send_one(can, can::SlotAssignment{swarm.epoch(), agent, swarm.slots().slot_of(agent), n},
             counters_.slot, cfg.id, diag);
    --assignment_frames_left_;
  }
}

void Broadcast::send(hal::CanPort& can, const BroadcastInputs& in, const AgentConfig& cfg,
                     Diagnostics& diag) {
  now_ = in.now;
  switch (in.announce.slots) {
    case Announcements::Slots::Start:  // each agent's frame slot_repeats times
      assignment_frames_left_ = static_cast<std::uint8_t>(fm::min(
          255.0f, static_cast<float>(cfg.agent_count) * static_cast<float>(cfg.slot_repeats)));
      assignment_cursor_ = 0;
      break;
    case Announcements::Slots::Stop:
      assignment_frames_left_ = 0;
      break;
    case Announcements::Slots::Keep:
      break;
  }
  if (in.announce.formation_regained) formation_announce_ = 10;  // a second at 10 Hz

  const hal::LocalizationFix& fix = in.fix;
  const ControllerStatus& status = in.status;
  const can::Phase phase = in.swarm.phase();
  const auto rate_phase = static_cast<std::uint16_t>(cfg.id);
  const bool leader = in.swarm.leads(cfg.id) && cfg.algorithm == Algorithm::Dfrpsr;
  // While Turn-Back flies to a table in force, the table goes out again, each agent's frame
  // once, every heartbeat period after its first burst: a follower that missed its frame, or
  // the whole set, has it within a period (as the ReshapeCommand's repeat does for the phase).
  if (leader && assignment_frames_left_ == 0 && phase == can::Phase::TurnBack &&
      in.swarm.assignment_applied() && rate_due(in.now, cfg.heartbeat_period_ticks, rate_phase)) {
    assignment_frames_left_ = cfg.agent_count;
    assignment_cursor_ = 0;
  }
  if (leader) send_slot_assignments(can, in.swarm, cfg, diag);
  if (rate_due(in.now, cfg.state_period_ticks, rate_phase)) {
    if (fix.valid) {
      send_one(can, can::AgentPose{fix.x_m, fix.y_m, fix.heading_rad * kDegPerRad}, counters_.pose,
               cfg.id, diag);
    }
    send_one(can,
             can::AgentMotion{fix.vx_mps, fix.vy_mps, status.mode, status.role, status.leader,
                              status.slot},
             counters_.motion, cfg.id, diag);
    if (leader) {
      const Detection& d = in.detection;
      if (d.obs_flag) {
        send_one(can,
                 can::ObstacleReport{
                     d.count > 15 ? std::uint8_t{15} : d.count, fm::min(d.nearest_m, 204.75f),
                     d.obstacles[d.count - 1u].left_edge_rad * kDegPerRad,
                     d.obstacles[0].right_edge_rad * kDegPerRad, d.obs_ang_rad * kDegPerRad},
                 counters_.obstacle, cfg.id, diag);
      }
      const GapTrack& gap = in.gap;
      if (gap.latched && phase != can::Phase::Formation) {
        send_one(can, can::GapReport{gap.centre.x, gap.centre.y, fm::min(gap.width_m, 102.375f)},
                 counters_.gap, cfg.id, diag);
      }
      // Every period while an episode lasts (a follower that missed one frame is right again
      // 100 ms later), and for a second after it ended.
      if (phase != can::Phase::Formation || formation_announce_ > 0) {
        if (phase == can::Phase::Formation) --formation_announce_;
        const ReshapeDecision& r = in.swarm.decision();
        send_one(
            can,
            can::ReshapeCommand{in.swarm.epoch(), r.reshape_case, r.merge, phase,
                                fm::min(cfg.queue_spacing_m, 25.5f), r.heading_rad * kDegPerRad},
            counters_.reshape, cfg.id, diag);
      }
    }
  }
  if (rate_due(in.now, cfg.heartbeat_period_ticks, rate_phase)) {
    const std::uint64_t up_us = static_cast<std::uint64_t>(in.now - in.boot) * in.tick_period_us;
    std::uint8_t health = 0;
    if (fix.valid) health |= can::kHealthLocalization;
    if (in.scan_valid) health |= can::kHealthRangeSensor;
    const hal::CanCounters cc = can.counters();
    if (cc.bus_errors != 0 || cc.rx_dropped != 0 || cc.tx_dropped != 0) {
      health |= can::kHealthCanErrors;
    }
    if (diag.overruns != 0) health |= can::kHealthOverrun;
    if (diag.leader_lost != 0) health |= can::kHealthNeighbourLost;
    if (security_ != nullptr && security_->id_conflict()) health |= can::kHealthIdConflict;
    // Uptime saturates at the field's maximum (about 12 days) rather than stop the heartbeat.
    constexpr std::uint64_t kMaxUptime = 1048575u;
    const std::uint64_t up_s = up_us / 1000000u;
    send_one(can,
             can::Heartbeat{static_cast<std::uint32_t>(up_s < kMaxUptime ? up_s : kMaxUptime),
                            health, status.mode, saturate8(diag.rejected_total()), status.failsafe,
                            in.swarm.leader()},
             counters_.heartbeat, cfg.id, diag);
  }
}

}  // namespace swarm::fw
