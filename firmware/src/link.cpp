#include "firmware/link.hpp"

#include "firmware/capacities.hpp"

namespace swarm::fw {
namespace {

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

Shape current_shape(const hal::LocalizationFix& fix, const NeighbourView& others, can::NodeId self,
                    std::uint8_t agent_count) {
  Shape shape;
  for (std::uint8_t id = 1; id <= agent_count && id <= kMaxAgents; ++id) {
    if (id == self) {
      if (fix.valid) shape.set(id, fix.x_m, fix.y_m);
      continue;
    }
    NeighbourState s;
    if (others.locate(id, s)) shape.set(id, s.position.x, s.position.y);
  }
  return shape;
}

bool Link::open(const can::WireFrame& in, hal::Tick now, can::Frame& out, Diagnostics& diag) {
  if (security_ == nullptr) {
    if (in.fd) {
      ++diag.rx_fd_without_key;  // a keyed node's frame, or a stranger's: nothing to check it by
      return false;
    }
    out = in.classic();
    return true;
  }
  switch (security_->open(in, now, out)) {
    case OpenResult::Authentic:
    case OpenResult::Unsecured:
      return true;
    case OpenResult::OwnEcho:
      return false;  // our own frame looped back: not a rejection
    default:
      ++diag.rx_unauthentic;
      return false;
  }
}

void Link::receive(hal::CanPort& can, hal::Tick now, const AgentConfig& cfg, SwarmState& swarm,
                   Diagnostics& diag) {
  can::WireFrame w;
  std::size_t n = 0;
  while (n < kMaxRxFramesPerStep && can.receive(w)) {
    ++n;
    ++diag.rx_frames;
    can::Frame f;
    if (!open(w, now, f, diag)) continue;
    can::Message m;
    const can::Status st = can::decode(f, m);
    if (st != can::Status::Ok) {
      ++diag.rx_rejected[static_cast<std::uint8_t>(st)];
      continue;
    }
    dispatch(m, now, cfg, swarm, diag);
  }
  if (n == kMaxRxFramesPerStep) ++diag.rx_backlog;
}

void Link::dispatch(const can::Message& m, hal::Tick now, const AgentConfig& cfg, SwarmState& swarm,
                    Diagnostics& diag) {
  if (m.type == can::MessageType::Sync) {
    ++diag.rx_not_for_agents;  // lockstep is the HAL's business, not the controller's
    return;
  }
  if (m.sender == cfg.id) {
    ++diag.rx_own_id;  // another node using our ID, or a reflected frame
    return;
  }
  if (m.sender < 1 || m.sender > cfg.agent_count) {
    ++diag.rx_foreign_id;
    return;
  }
  if (!table_.accept_sequence(m.sender, stream_of(m.type), m.counter, diag.rx_lost,
                              diag.rx_resync)) {
    ++diag.rx_repeated;
    return;
  }
  ++diag.rx_accepted;
  table_.on_frame(m.sender, now);
  const bool from_leader = m.sender == swarm.leader();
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
      if (from_leader) {
        swarm.on_reshape_command(m.reshape, cfg);
      } else {
        swarm.on_rival_reshape(m.reshape);  // a rival leader's epoch: a take-over passes it
      }
      break;
    case can::MessageType::SlotAssignment:
      if (from_leader) swarm.on_slot_assignment(m.slot, cfg);
      break;
    case can::MessageType::GapReport:
      if (from_leader) swarm.on_gap_report(m.gap);
      break;
    case can::MessageType::ObstacleReport:
      break;  // informative: the ReshapeCommand carries what followers act on
    case can::MessageType::Sync:
      break;
  }
}

}  // namespace swarm::fw
