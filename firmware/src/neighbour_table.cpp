#include "firmware/neighbour_table.hpp"

#include "firmware/fmath.hpp"

namespace swarm::fw {

bool NeighbourTable::accept_sequence(can::NodeId id, Stream stream, std::uint8_t counter,
                                     std::uint32_t& lost, std::uint32_t& resyncs) {
  if (!valid_id(id) || stream >= kStreamCount) return false;
  std::uint8_t missed = 0;
  switch (entries_[id].sequence[stream].check(counter, missed)) {
    case can::Sequence::Repeated:
      return false;
    case can::Sequence::Lost:
      lost += missed;
      return true;
    case can::Sequence::Resync:
      ++resyncs;
      return true;
    case can::Sequence::First:
    case can::Sequence::Fresh:
      return true;
  }
  return true;
}

void NeighbourTable::on_pose(can::NodeId id, const can::AgentPose& m, hal::Tick now) {
  if (!valid_id(id)) return;
  entries_[id].pose = m;
  entries_[id].pose_tick = now;
  entries_[id].has_pose = true;
}

void NeighbourTable::on_motion(can::NodeId id, const can::AgentMotion& m, hal::Tick now) {
  if (!valid_id(id)) return;
  entries_[id].motion = m;
  entries_[id].motion_tick = now;
  entries_[id].has_motion = true;
}

void NeighbourTable::on_heartbeat(can::NodeId id, const can::Heartbeat& m, hal::Tick now) {
  if (!valid_id(id)) return;
  entries_[id].heartbeat_tick = now;
  entries_[id].named_leader = m.leader;
  entries_[id].has_heartbeat = true;
}

bool NeighbourTable::online(can::NodeId id, hal::Tick now, std::uint16_t offline_after) const {
  if (!valid_id(id)) return false;
  const Entry& e = entries_[id];
  return e.has_heartbeat && now - e.heartbeat_tick < offline_after;
}

void NeighbourTable::on_frame(can::NodeId id, hal::Tick now) {
  if (!valid_id(id)) return;
  entries_[id].frame_tick = now;
  entries_[id].has_frame = true;
  any_frame_tick_ = now;
  has_any_frame_ = true;
}

float NeighbourTable::hold_speed(float vx, float vy) {
  return fm::hypot(vx, vy);
}

bool NeighbourTable::heard(can::NodeId id, hal::Tick now, std::uint16_t timeout) const {
  if (!valid_id(id)) return false;
  const Entry& e = entries_[id];
  return e.has_frame && now - e.frame_tick < timeout;
}

std::uint8_t NeighbourTable::online_count(hal::Tick now, std::uint16_t offline_after) const {
  std::uint8_t n = 0;
  for (std::size_t id = 1; id <= kMaxAgents; ++id) {
    if (online(static_cast<can::NodeId>(id), now, offline_after)) ++n;
  }
  return n;
}

bool NeighbourTable::state(can::NodeId id, hal::Tick now, std::uint16_t stale_after, float dt_s,
                           NeighbourState& out) const {
  if (!locate(id, now, stale_after, dt_s, out)) return false;
  describe(id, out);
  return true;
}

}  // namespace swarm::fw
